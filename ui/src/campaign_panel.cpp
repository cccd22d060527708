// The campaign editor: the plan's fields, built from the plan's own field table (bench/plan_fields.h:
// labels, units, ranges, defaults, help) and validated on every edit, the unfinished campaigns Start
// continues, the devices line and Load/Save. The run display (progress, queue, banner, stop
// reasons) is in campaign_panel_run.cpp.
#include "nf/ui/campaign_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFontMetrics>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPalette>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QStyle>
#include <QTableView>
#include <QVBoxLayout>

#include <algorithm>
#include <climits>
#include <cmath>
#include <functional>
#include <sstream>
#include <vector>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/input/output_file.h"
#include "nf/ui/detail_message.h"

namespace nf::ui {

namespace {
// The editor's column: wide enough for its labels and values, narrow enough that the queue beside
// it shows all its columns at 1280 px.
constexpr int kEditorMaxWidth = 420;
// Between the Plan form's rows: every row in a 1280x800 window, no scrolling.
constexpr int kRowSpacing = 3;
// The bad field is tinted through its palette, not a style sheet: a style sheet's border switches a
// spin box to style-sheet drawing, which hid its arrows and changed its height (the rows moved).
void markInvalid(QWidget* field, bool invalid) {
  field->setProperty("invalid", invalid);
  QPalette palette = field->style()->standardPalette();
  if (invalid) {
    palette.setColor(QPalette::Base, QColor(0xff, 0xd6, 0xd6));
    palette.setColor(QPalette::Button, QColor(0xff, 0xd6, 0xd6));
  }
  field->setPalette(invalid ? palette : QPalette());
}

QDoubleSpinBox* numberField(double lo, double hi, int decimals, const QString& unit) {
  auto* f = new QDoubleSpinBox;
  f->setRange(lo, hi);
  f->setDecimals(decimals);
  f->setSuffix(" " + unit);
  f->setKeyboardTracking(true);
  return f;
}

// The spin box's own range is wider than the plan allows, so an out-of-range value reaches the
// plan's validator and its message (which names the allowed range) rather than being clamped:
// ten spans beyond each end.
std::pair<double, double> widened(const bench::PlanRange& r) {
  const double span = std::max(r.hi - r.lo, 1.0);
  return {r.lo - 10.0 * span, r.hi + 10.0 * span};
}

int clampedInt(double v) {
  return static_cast<int>(std::clamp(v, double(INT_MIN), double(INT_MAX)));
}

// As many decimals as the unit's values are read to: seconds to 0.1, rates to 0.01, angles to 0.001.
int decimalsFor(const std::string& unit) {
  if (unit == "s") return 1;
  if (unit == "deg") return 3;
  return 2;
}

// A spin box asks for the width of its range's ends, and the ranges are widened ten spans beyond
// the plan's ("-3960.000 deg", a seed's 2147483647): the editor, and the queue beside it, were
// then too wide for a 1024 px screen. As wide as the values a plan holds is enough: the same spin
// box over ±9999 (a seed: nine digits), measured in its own font and style.
int typicalSpinWidth(const QAbstractSpinBox* field) {
  if (const auto* d = qobject_cast<const QDoubleSpinBox*>(field)) {
    QDoubleSpinBox probe;
    probe.setFont(d->font());
    probe.setDecimals(d->decimals());
    probe.setSuffix(d->suffix());
    probe.setRange(-9999.0, 9999.0);
    return std::min(field->sizeHint().width(), probe.sizeHint().width());
  }
  if (const auto* i = qobject_cast<const QSpinBox*>(field)) {
    QSpinBox probe;
    probe.setFont(i->font());
    probe.setSuffix(i->suffix());
    probe.setRange(0, 999999999);
    return std::min(field->sizeHint().width(), probe.sizeHint().width());
  }
  return field->sizeHint().width();
}

nlohmann::json::json_pointer pointerTo(const std::string& path) {
  std::string pointer = "/" + path;
  std::replace(pointer.begin(), pointer.end(), '.', '/');
  return nlohmann::json::json_pointer(pointer);
}

// "limits.fixed.pass_deg" -> "fixed".
std::string limitAlgorithm(const std::string& path) {
  const std::size_t first = path.find('.');
  return path.substr(first + 1, path.rfind('.') - first - 1);
}
}  // namespace

// --- CampaignPanel -----------------------------------------------------------------------------

struct CampaignPanel::EditorField {
  const bench::PlanFieldInfo* info = nullptr;
  QWidget* widget = nullptr;     // marked when a refusal names the field; check boxes: the box they are in
  QLayout* layout = nullptr;     // check boxes: their layout, a row of the form
  std::vector<QWidget*> inputs;  // what the operator edits (the widget, or each check box)
  /// Shows the field's value in the plan's document (its default when the document omits it).
  std::function<void(const nlohmann::json& value)> show;
  /// Puts the edited value into the document; `error` gets the editor's own refusal (text that is
  /// not even a number), the first one wins.
  std::function<void(nlohmann::json& doc, std::string& error)> put;
};

QString CampaignPanel::planFieldHelp(const std::string& path) {
  const bench::PlanFieldInfo* f = bench::findPlanField(path);
  if (f == nullptr || f->help.empty()) return {};
  return QString::fromStdString("campaign." + f->path + ": " + f->help);
}

std::shared_ptr<CampaignPanel::EditorField> CampaignPanel::makeField(const bench::PlanFieldInfo& f) {
  auto e = std::make_shared<EditorField>();
  e->info = &f;
  const nlohmann::json::json_pointer at = pointerTo(f.path);
  const QString unit = QString::fromStdString(f.unit);
  auto revalidate = [this] {
    if (filling_) return;
    modified_ = true;
    validate();
  };
  switch (f.kind) {
    case bench::PlanFieldKind::kText: {
      auto* w = new QLineEdit;
      w->setPlaceholderText(QString::fromStdString(f.hint));
      e->show = [w](const nlohmann::json& v) {
        w->setText(QString::fromStdString(v.is_string() ? v.get<std::string>() : ""));
      };
      // An optional field left blank is "not given": the plan then writes it back neither, as it
      // would for a file without it.
      const bool optional = f.optional;
      e->put = [w, at, optional](nlohmann::json& doc, std::string&) {
        const std::string text = optional ? w->text().trimmed().toStdString() : w->text().toStdString();
        if (optional && text.empty()) {
          if (doc.contains(at)) doc[at.parent_pointer()].erase(at.back());
        } else {
          doc[at] = text;
        }
      };
      connect(w, &QLineEdit::textEdited, this, revalidate);
      e->widget = w;
      break;
    }
    case bench::PlanFieldKind::kNumberList: {
      auto* w = new QLineEdit;
      w->setPlaceholderText(QString::fromStdString(f.hint));
      e->show = [w](const nlohmann::json& v) {
        QStringList items;
        for (const nlohmann::json& x : v) items << QString::number(x.get<double>(), 'g', 10);
        w->setText(items.join(", "));
      };
      e->put = [w, at, path = f.path](nlohmann::json& doc, std::string& error) {
        nlohmann::json list = nlohmann::json::array();
        const QStringList parts = w->text().split(',', Qt::SkipEmptyParts);
        for (int i = 0; i < parts.size(); ++i) {
          bool ok = false;
          const double v = parts[i].trimmed().toDouble(&ok);
          if (!ok && error.empty()) {
            error = "campaign." + path + "[" + std::to_string(i) + "]: '" + parts[i].trimmed().toStdString() +
                    "' is not a number";
          }
          list.push_back(v);
        }
        doc[at] = list;
      };
      connect(w, &QLineEdit::textEdited, this, revalidate);
      e->widget = w;
      break;
    }
    case bench::PlanFieldKind::kInteger:
    case bench::PlanFieldKind::kSeed: {
      auto* w = new QSpinBox;
      if (f.range) {
        const auto [lo, hi] = widened(*f.range);
        w->setRange(std::max(0, clampedInt(lo)), clampedInt(hi));
      } else {
        w->setRange(0, INT_MAX);  // a seed: the spin box's whole range
      }
      if (!unit.isEmpty()) w->setSuffix(" " + unit);
      e->show = [w](const nlohmann::json& v) { w->setValue(static_cast<int>(v.get<double>())); };
      e->put = [w, at](nlohmann::json& doc, std::string&) { doc[at] = w->value(); };
      connect(w, qOverload<int>(&QSpinBox::valueChanged), this, revalidate);
      e->widget = w;
      break;
    }
    case bench::PlanFieldKind::kNumber: {
      const auto [lo, hi] = widened(*f.range);
      auto* w = numberField(lo, hi, decimalsFor(f.unit), unit);
      e->show = [w](const nlohmann::json& v) { w->setValue(v.get<double>()); };
      e->put = [w, at](nlohmann::json& doc, std::string&) { doc[at] = w->value(); };
      connect(w, qOverload<double>(&QDoubleSpinBox::valueChanged), this, revalidate);
      e->widget = w;
      break;
    }
    case bench::PlanFieldKind::kChoice: {
      auto* w = new QComboBox;
      for (const std::string& c : f.choices) w->addItem(QString::fromStdString(c));
      e->show = [w](const nlohmann::json& v) { w->setCurrentText(QString::fromStdString(v.get<std::string>())); };
      e->put = [w, at](nlohmann::json& doc, std::string&) { doc[at] = w->currentText().toStdString(); };
      connect(w, qOverload<int>(&QComboBox::currentIndexChanged), this, revalidate);
      e->widget = w;
      break;
    }
    case bench::PlanFieldKind::kChoiceList: {
      // A layout in the form's row, not a widget of its own: it takes the form's spacing.
      auto* grid = new QGridLayout;
      e->layout = grid;
      std::vector<std::pair<std::string, QCheckBox*>> boxes;
      for (const std::string& c : f.choices) {
        auto* box = new QCheckBox(QString::fromStdString(c));
        // One a row: two a row made the editor too wide for the queue beside it at 1280 px.
        grid->addWidget(box, static_cast<int>(boxes.size()), 0);
        boxes.emplace_back(c, box);
        e->inputs.push_back(box);
        connect(box, &QCheckBox::toggled, this, revalidate);
      }
      e->show = [boxes](const nlohmann::json& v) {
        for (const auto& [name, box] : boxes) box->setChecked(std::find(v.begin(), v.end(), name) != v.end());
      };
      e->put = [boxes, at](nlohmann::json& doc, std::string&) {
        nlohmann::json list = nlohmann::json::array();
        for (const auto& [name, box] : boxes) {
          if (box->isChecked()) list.push_back(name);
        }
        doc[at] = list;
      };
      break;
    }
    case bench::PlanFieldKind::kOther:
      return nullptr;
  }
  if (e->inputs.empty()) e->inputs.push_back(e->widget);
  if (auto* spin = qobject_cast<QAbstractSpinBox*>(e->widget)) spin->setMaximumWidth(typicalSpinWidth(spin));
  // A line edit asks for 17 characters whatever it holds: no wider than the spin boxes beside it
  // (a long list of azimuths scrolls inside it, its tooltip names the field).
  if (auto* line = qobject_cast<QLineEdit*>(e->widget)) {
    QDoubleSpinBox probe;
    probe.setDecimals(3);
    probe.setSuffix(" deg");
    probe.setRange(-9999.0, 9999.0);
    line->setMaximumWidth(std::max(line->minimumSizeHint().width(), probe.sizeHint().width()));
  }
  const QString help = planFieldHelp(f.path);
  for (QWidget* input : e->inputs) input->setToolTip(help);
  return e;
}

CampaignPanel::CampaignPanel(QWidget* parent) : QWidget(parent) {
  buildEditor();
  bench::CampaignPlan initial;
  initial.name = "new campaign";
  initial.azimuths_deg = {0.0, 90.0, 180.0, 270.0};
  setPlan(bench::campaignPlanFromJson(bench::campaignPlanToJson(initial)));
}

void CampaignPanel::buildEditor() {
  using bench::PlanFieldGroup;
  plan_box_ = new QGroupBox("Plan");
  auto* plan_box = plan_box_;
  auto* form = new QFormLayout(plan_box);
  form->setVerticalSpacing(kRowSpacing);

  limits_box_ = new QGroupBox("Acceptance limits |heading error|");
  auto* limits_box = limits_box_;
  auto* limits = new QGridLayout(limits_box);
  // Two algorithms a row, beside the queue: in the editor's column the limits made the form taller
  // than a 1280x800 window shows.
  limits->setContentsMargins(6, 2, 6, 2);
  limits->setVerticalSpacing(2);
  std::vector<std::string> limit_algorithms;  // in the table's order, each with its bounds' columns

  // One untitled row beside the queue: in the editor's column two more rows would not fit a
  // 1280x800 window, and a titled box took the queue two of its rows.
  lab_box_ = new QGroupBox;
  lab_box_->setFlat(true);
  auto* lab = new QHBoxLayout(lab_box_);
  lab->setContentsMargins(0, 0, 0, 0);

  for (const bench::PlanFieldInfo& info : bench::planFields()) {
    if (info.group == PlanFieldGroup::kFileOnly) continue;
    std::shared_ptr<EditorField> field = makeField(info);
    if (!field) continue;
    fields_.push_back(field);
    QWidget* w = field->widget;
    const QString label = QString::fromStdString(info.label);
    switch (info.group) {
      case PlanFieldGroup::kTrials: {
        // A spin box shows its unit as a suffix; a text field's unit goes into its caption.
        const bool suffixed = qobject_cast<QAbstractSpinBox*>(w) != nullptr;
        auto* caption =
            new QLabel(suffixed || info.unit.empty() ? label : label + " [" + QString::fromStdString(info.unit) + "]");
        caption->setToolTip(planFieldHelp(info.path));
        if (field->layout != nullptr) {
          form->addRow(caption, field->layout);
          field->widget = field->inputs.front()->parentWidget();
        } else {
          form->addRow(caption, w);
        }
        break;
      }
      case PlanFieldGroup::kLimits: {
        const std::string algorithm = limitAlgorithm(info.path);
        const bool first_bound =
            std::find(limit_algorithms.begin(), limit_algorithms.end(), algorithm) == limit_algorithms.end();
        if (first_bound) limit_algorithms.push_back(algorithm);
        const int slot = static_cast<int>(std::find(limit_algorithms.begin(), limit_algorithms.end(), algorithm) -
                                          limit_algorithms.begin());
        const int row = 1 + slot / 2;
        const int base_column = 3 * (slot % 2);
        int bound_column = base_column + 1;
        while (limits->itemAtPosition(row, bound_column) != nullptr) ++bound_column;
        if (first_bound) limits->addWidget(new QLabel(QString::fromStdString(algorithm)), row, base_column);
        if (limits->itemAtPosition(0, bound_column) == nullptr) limits->addWidget(new QLabel(label), 0, bound_column);
        // The range's "-1000.000 deg" would set their width; a limit reads "0.300 deg".
        w->setMinimumWidth(QFontMetrics(w->font()).horizontalAdvance("00.000 deg") + 30);
        limits->addWidget(w, row, bound_column);
        break;
      }
      case PlanFieldGroup::kLab: {
        auto* caption = new QLabel(label);
        caption->setBuddy(w);
        caption->setToolTip(planFieldHelp(info.path));
        lab->addWidget(caption);
        // Room for the placeholder: the lab store's connection string is the long one.
        lab->addWidget(w, std::max(1, static_cast<int>(info.hint.size()) / 16));
        break;
      }
      case PlanFieldGroup::kFileOnly:
        break;
    }
  }

  validation_label_ = new QLabel;
  validation_label_->setWordWrap(true);
  // The devices the run will use, before Start: a plan's devices are not in the editor, and --sim
  // replaces them.
  devices_label_ = new QLabel;
  devices_label_->setWordWrap(true);
  devices_label_->setTextFormat(Qt::PlainText);
  devices_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  devices_label_->setToolTip(
      "The devices the run will use: the plan's campaign.devices (docs/campaign-plan.md); --sim runs the simulated "
      "pair. Speed max: as fast as the computer computes the simulation.");

  load_button_ = new QPushButton("Load plan...");
  save_button_ = new QPushButton("Save plan...");
  start_button_ = new QPushButton("Start");
  start_button_->setToolTip("Start the campaign (Ctrl+R)");
  pause_button_ = new QPushButton("Pause");
  pause_button_->setToolTip("Hold before the next trial (Ctrl+P)");
  abort_button_ = new QPushButton("Abort");
  abort_button_->setToolTip("Stop the table, mark the running trial aborted (Ctrl+.)");
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(load_button_);
  buttons->addWidget(save_button_);
  buttons->addStretch(1);
  buttons->addWidget(start_button_);
  buttons->addWidget(pause_button_);
  buttons->addWidget(abort_button_);

  // After a restart the stopped campaign is in the database only: it is offered here, with how far
  // it got and its unit, so Start continues it rather than silently starting trial 1 again.
  resume_combo_ = new QComboBox;
  resume_combo_->setObjectName("resume_choice");
  resume_combo_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
  resume_combo_->setMinimumContentsLength(40);
  resume_combo_->setToolTip(
      "The database holds unfinished campaigns of this plan: Start continues the one chosen "
      "(its finished trials are kept), or starts a new campaign from trial 1");
  resume_row_ = new QWidget;
  auto* resume_layout = new QHBoxLayout(resume_row_);
  resume_layout->setContentsMargins(0, 0, 0, 0);
  auto* resume_caption = new QLabel("<b>Start continues:</b>");
  resume_caption->setBuddy(resume_combo_);
  resume_layout->addWidget(resume_caption);
  resume_layout->addWidget(resume_combo_, 1);
  resume_row_->hide();

  progress_ = new QProgressBar;
  progress_->setRange(0, 1000);
  progress_->setValue(0);
  // The share done, as a number too: a bar alone is hard to read across the room.
  progress_->setTextVisible(true);
  progress_->setFormat("%p %");
  progress_label_ = new QLabel("idle");
  // A stop reason can be a paragraph (a device's error text): it wraps, never widens the window.
  progress_label_->setWordWrap(true);
  progress_label_->setTextFormat(Qt::RichText);
  progress_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  banner_label_ = new QLabel;
  banner_label_->setWordWrap(true);
  banner_label_->hide();
  stop_message_ = new DetailMessage;
  log_label_ = new QLabel;
  log_label_->setWordWrap(true);
  log_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);

  queue_ = new TrialQueueModel(this);
  queue_view_ = new QTableView;
  queue_view_->setModel(queue_);
  queue_view_->verticalHeader()->setVisible(false);
  queue_view_->horizontalHeader()->setStretchLastSection(true);
  // Detail, the last column, takes what is left (its tooltip has the whole reason): with the
  // vertical scroll bar of a long queue, its header's width pushed the view into a horizontal
  // scroll for a dozen pixels of an empty column.
  queue_view_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  queue_view_->setSelectionBehavior(QAbstractItemView::SelectRows);
  queue_view_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  queue_view_->verticalHeader()->setDefaultSectionSize(22);
  // Three rows at the least, whatever else the column holds: a queue that shows fewer tells the
  // operator nothing of what comes next (the header clamps the rows to its font, so ask it).
  queue_view_->setMinimumHeight(queue_view_->horizontalHeader()->sizeHint().height() +
                                3 * queue_view_->verticalHeader()->defaultSectionSize() +
                                2 * queue_view_->frameWidth());
  {
    // Widths from the font: the header's own size hint or the widest value the column shows after
    // a run, whichever is wider, so nothing is elided; Detail takes the rest (its tooltip has all of
    // a long reason) and the columns fit the view at 1280x800 without a horizontal scroll.
    const QFontMetrics fm(queue_view_->font());
    const std::pair<int, std::vector<const char*>> widest[] = {
        {TrialQueueModel::kIndex, {"9999"}},
        {TrialQueueModel::kAzimuth, {"359.9"}},
        {TrialQueueModel::kAlgorithm, {"continuous-ext"}},
        {TrialQueueModel::kRepeat, {"99"}},
        // Every status a row can show (TrialQueueModel::onProgress, onTrialDone, setReport).
        {TrialQueueModel::kStatus,
         {"pending", "running 100%", "paused", "suspended", "finished", "completed", "aborted", "failed"}},
        {TrialQueueModel::kAttempt, {"9"}},
        {TrialQueueModel::kError, {"-179.9999"}},
        {TrialQueueModel::kSigma, {"99.9999"}},
        {TrialQueueModel::kVerdict, {"marginal"}}};
    for (const auto& [column, texts] : widest) {
      int cell = 0;
      // + the item delegate's margins (3 px a side and its focus frame's 1).
      for (const char* text : texts) cell = std::max(cell, fm.horizontalAdvance(QString::fromUtf8(text)) + 8);
      queue_view_->setColumnWidth(column, std::max(cell, queue_view_->horizontalHeader()->sectionSizeHint(column)));
    }
  }
  // Several units: each unit's state as a chip in Units; a single unit's queue has no such column.
  queue_view_->setItemDelegateForColumn(TrialQueueModel::kUnits, new UnitStatesDelegate(queue_view_));
  queue_view_->setColumnHidden(TrialQueueModel::kUnits, true);
  connect(queue_, &QAbstractItemModel::modelReset, this, [this] {
    const int units = queue_->unitCount();
    queue_view_->setColumnHidden(TrialQueueModel::kUnits, units == 0);
    if (units > 0) {
      queue_view_->setColumnWidth(TrialQueueModel::kUnits,
                                  std::max(UnitStatesDelegate::width(QFontMetrics(queue_view_->font()), units),
                                           queue_view_->horizontalHeader()->sectionSizeHint(TrialQueueModel::kUnits)));
    }
  });

  auto* left_widget = new QWidget;
  left_widget->setMaximumWidth(kEditorMaxWidth);
  auto* left = new QVBoxLayout(left_widget);
  left->setContentsMargins(0, 0, 0, 0);
  left->addWidget(plan_box);
  left->addStretch(1);
  auto* right = new QVBoxLayout;
  right->addLayout(buttons);
  right->addWidget(resume_row_);
  // Next to Start, outside the scrolling editor; side by side, so the queue keeps its rows at 800 px.
  auto* plan_state = new QHBoxLayout;
  plan_state->addWidget(validation_label_, 1);
  plan_state->addWidget(devices_label_, 2);
  right->addLayout(plan_state);
  right->addWidget(limits_box);
  right->addWidget(lab_box_);
  right->addWidget(progress_);
  right->addWidget(progress_label_);
  right->addWidget(stop_message_);
  right->addWidget(banner_label_);
  right->addWidget(queue_view_, 1);
  right->addWidget(log_label_);
  auto* top = new QHBoxLayout(this);
  // The editor scrolls rather than forcing the window taller than a laptop screen.
  auto* left_scroll = new QScrollArea;
  left_scroll->setWidget(left_widget);
  left_scroll->setWidgetResizable(true);
  left_scroll->setFrameShape(QFrame::NoFrame);
  left_scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  // The editor fits the tab's height on the screens it is laid out for (a test checks 1024x768),
  // so no room is kept for a vertical scroll bar: the queue beside it needs those pixels.
  left_scroll->setMinimumWidth(std::min(left_widget->sizeHint().width(), kEditorMaxWidth) + 4);
  left_scroll->setMaximumWidth(kEditorMaxWidth + 20);
  top->addWidget(left_scroll, 0);
  top->addLayout(right, 1);

  connect(load_button_, &QPushButton::clicked, this, [this] {
    const QString path =
        QFileDialog::getOpenFileName(this, "Load campaign plan", plan_path_, "Campaign plans (*.json)");
    if (path.isEmpty()) return;
    QString error;
    if (!loadPlanFile(path, &error)) validation_label_->setText("<b>Cannot load:</b> " + error.toHtmlEscaped());
  });
  connect(save_button_, &QPushButton::clicked, this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, "Save campaign plan", plan_path_, "Campaign plans (*.json)");
    if (path.isEmpty()) return;
    QString error;
    if (!savePlanFile(path, &error)) validation_label_->setText("<b>Cannot save:</b> " + error.toHtmlEscaped());
  });
  connect(start_button_, &QPushButton::clicked, this, [this] {
    if (!plan_ || running_) return;
    emit startRequested();
  });
  connect(pause_button_, &QPushButton::clicked, this, [this] {
    if (running_) emit pauseRequested(!paused_);
  });
  connect(abort_button_, &QPushButton::clicked, this, [this] {
    if (running_) emit abortRequested();
  });
}

void CampaignPanel::fillFields(const bench::CampaignPlan& plan) {
  filling_ = true;
  const nlohmann::json doc = bench::campaignPlanToJson(plan);
  for (const auto& field : fields_) {
    const nlohmann::json::json_pointer at = pointerTo(field->info->path);
    field->show(doc.contains(at) ? doc.at(at) : field->info->default_value);
  }
  filling_ = false;
}

void CampaignPanel::setPlan(const bench::CampaignPlan& plan, const QString& path) {
  base_ = bench::campaignPlanToJson(plan);
  plan_path_ = path;
  fillFields(plan);
  modified_ = false;
  validate();
  if (!path.isEmpty()) emit planPathChanged(path);
}

bool CampaignPanel::loadPlanFile(const QString& path, QString* error) {
  try {
    setPlan(bench::loadCampaignPlan(path.toStdString()), path);
    return true;
  } catch (const std::exception& e) {
    if (error != nullptr) *error = QString::fromStdString(e.what());
    return false;
  }
}

bool CampaignPanel::savePlanFile(const QString& path, QString* error) {
  if (!plan_) {
    if (error != nullptr) *error = "the plan is not valid: " + error_;
    return false;
  }
  // The old plan stays until the new one is complete (docs/input-files.md "Output files").
  try {
    input::OutputFile out(path.toStdString(), "plan");
    out.stream() << bench::campaignPlanToJson(*plan_).dump(2) << "\n";
    out.commit();
  } catch (const input::OutputError& e) {
    if (error != nullptr) *error = QString::fromStdString(e.what());
    return false;
  }
  plan_path_ = path;
  modified_ = false;
  emit planPathChanged(path);
  return true;
}

QWidget* CampaignPanel::fieldForPath(const std::string& path) const {
  // A refusal names the field, an element of it ("campaign.azimuths_deg[2]") or, for an object,
  // the object itself ("campaign.order"): that object's first field then.
  const std::string root = "campaign.";
  if (path.rfind(root, 0) != 0) return nullptr;
  const std::string key = path.substr(root.size());
  auto under = [](const std::string& p, const std::string& prefix) {
    return p == prefix || (p.rfind(prefix, 0) == 0 && (p[prefix.size()] == '.' || p[prefix.size()] == '['));
  };
  for (const auto& field : fields_) {
    if (under(key, field->info->path)) return field->widget;
  }
  for (std::string object = key;;) {
    for (const auto& field : fields_) {
      if (under(field->info->path, object)) return field->widget;
    }
    const std::size_t dot = object.rfind('.');
    if (dot == std::string::npos) break;
    object.resize(dot);
  }
  return nullptr;
}

QSpinBox* CampaignPanel::repeatsField() const {
  return qobject_cast<QSpinBox*>(fieldForPath("campaign.repeats"));
}
QLineEdit* CampaignPanel::azimuthsField() const {
  return qobject_cast<QLineEdit*>(fieldForPath("campaign.azimuths_deg"));
}
QLineEdit* CampaignPanel::benchIdField() const {
  return qobject_cast<QLineEdit*>(fieldForPath("campaign.bench_id"));
}
QLineEdit* CampaignPanel::publishToField() const {
  return qobject_cast<QLineEdit*>(fieldForPath("campaign.publish_to"));
}

void CampaignPanel::validate() {
  nlohmann::json doc = base_;
  std::string field_error;  // an azimuth that is not even a number: the editor's own message
  for (const auto& field : fields_) field->put(doc, field_error);

  if (bad_field_ != nullptr) markInvalid(bad_field_, false);
  bad_field_ = nullptr;
  std::string message = field_error;
  // The editor's own message names its field first, as the plan's do.
  std::string bad_path = field_error.substr(0, field_error.find_first_of("[:"));
  if (message.empty()) {
    try {
      plan_ = bench::campaignPlanFromJson(doc);
      error_.clear();
    } catch (const bench::ConfigError& e) {
      message = e.what();
      bad_path = e.field();
    } catch (const std::exception& e) {
      message = e.what();
    }
  }
  if (!message.empty()) {
    plan_.reset();
    error_ = QString::fromStdString(message);
    bad_field_ = fieldForPath(bad_path);
    if (bad_field_ != nullptr) markInvalid(bad_field_, true);
    // The last valid plan's trials would show values not being typed (40° while 400 is typed).
    if (!running_) queue_->clear();
    validation_label_->setText("<span style='color:#c00000'><b>Cannot start:</b> " + error_.toHtmlEscaped() +
                               "</span>");
  } else {
    const std::size_t n = bench::planTrials(*plan_).size();
    validation_label_->setText(QString("<span style='color:#006000'>Plan valid: %1 trials.</span>").arg(n));
    if (!running_) queue_->setPlan(*plan_);
  }
  showDevices();
  updateButtons();
  emit planChanged();
}

void CampaignPanel::setResumable(const std::vector<bench::ResumableCampaign>& campaigns) {
  resumable_ = campaigns;
  resume_combo_->clear();
  for (const bench::ResumableCampaign& c : resumable_) {
    QString text = QString::fromStdString(bench::describeResumable(c));
    if (!c.same_unit) text += " · another unit than the plan's";
    resume_combo_->addItem(text, QVariant::fromValue<qlonglong>(c.id));
  }
  resume_combo_->addItem("a new campaign, from trial 1", QVariant::fromValue<qlonglong>(0));
  resume_row_->setVisible(!resumable_.empty());
  if (!running_) {
    progress_label_->setText(
        resumable_.empty()
            ? QString("idle")
            : QString("idle · %1 stopped unfinished: Start resumes it")
                  .arg(QString::fromStdString(bench::describeResumable(resumable_.front())).toHtmlEscaped()));
  }
}

std::optional<bench::ResumableCampaign> CampaignPanel::chosenResume() const {
  if (resume_row_->isHidden()) return std::nullopt;
  const qlonglong id = resume_combo_->currentData().toLongLong();
  for (const bench::ResumableCampaign& c : resumable_) {
    if (c.id == id) return c;
  }
  return std::nullopt;
}

bool CampaignPanel::isMarkedInvalid(const QWidget* field) {
  return field != nullptr && field->property("invalid").toBool();
}

void CampaignPanel::setForceSimulated(bool force) {
  force_simulated_ = force;
  showDevices();
}

bool CampaignPanel::tableSimulated() const {
  return plan_ && (bench::runsSimulated(*plan_, force_simulated_) ||
                   plan_->devices.turntable.kind == bench::TurntableKind::kSimulated);
}

QString CampaignPanel::devicesText() const {
  if (!plan_) return {};
  const bench::DevicesConfig& d = plan_->devices;
  const QString speed = d.simulation.speed > 0.0 ? QString("%1× wall time").arg(d.simulation.speed) : QString("max");
  if (bench::runsSimulated(*plan_, force_simulated_)) {
    const bool replaced = force_simulated_ && (d.turntable.kind != bench::TurntableKind::kSimulated ||
                                               d.imu.kind != bench::ImuKind::kSimulated);
    return QString("Devices: simulated table and IMU%1, speed %2, seed %3, %4 Hz")
        .arg(replaced ? " (--sim, not the plan's)" : "")
        .arg(speed)
        .arg(d.simulation.seed)
        .arg(d.imu.sample_rate_hz);
  }
  QString table = d.turntable.kind == bench::TurntableKind::kSimulated
                      ? QString("simulated turntable")
                      : "turntable Modbus " + QString::fromStdString(d.turntable.url);
  if (!d.turntable.profile.empty()) table += ", profile " + QString::fromStdString(d.turntable.profile);
  QString imu;
  switch (d.imu.kind) {
    case bench::ImuKind::kSimulated:
      imu = "simulated IMU";
      break;
    case bench::ImuKind::kSocketCan:
      imu = "IMU on SocketCAN " + QString::fromStdString(d.imu.interface);
      break;
    case bench::ImuKind::kSlcan:
      imu = QString("IMU on SLCAN %1 at %2 bit/s").arg(QString::fromStdString(d.imu.port)).arg(d.imu.bitrate);
      break;
    case bench::ImuKind::kCandump:
      imu = "IMU replayed from " + QString::fromStdString(d.imu.file);
      break;
  }
  if (!d.imu.profile.empty()) imu += ", profile " + QString::fromStdString(d.imu.profile);
  return QString("Devices: real, wall time: %1; %2 at %3 Hz").arg(table, imu).arg(d.imu.sample_rate_hz);
}

void CampaignPanel::showDevices() {
  devices_label_->setText(devicesText());
  devices_label_->setVisible(plan_.has_value());
}

QString CampaignPanel::validationMessage() const {
  return error_;
}

void CampaignPanel::updateButtons() {
  start_button_->setEnabled(plan_.has_value() && !running_);
  start_button_->setToolTip(plan_ ? QString("Start the campaign (Ctrl+R)") : "Cannot start: " + error_);
  pause_button_->setEnabled(running_);
  pause_button_->setText(paused_ ? "Resume" : "Pause");
  abort_button_->setEnabled(running_);
  load_button_->setEnabled(!running_);
  resume_combo_->setEnabled(!running_);
  // An invalid plan has no trials: the queue is empty, and says why.
  queue_view_->setEnabled(running_ || plan_.has_value());
  queue_view_->setToolTip(running_ || plan_ ? QString() : "The plan is invalid: its trials are shown once it is valid");
  // The running campaign is the plan as it was at Start: editing it mid-run would show a plan that
  // is not the one running.
  plan_box_->setEnabled(!running_);
  limits_box_->setEnabled(!running_);
  lab_box_->setEnabled(!running_);
  plan_box_->setTitle(running_ ? "Plan (read-only while the campaign runs)" : "Plan");
  emit runControlsChanged();
}

}  // namespace nf::ui
