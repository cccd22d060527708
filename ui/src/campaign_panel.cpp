// The campaign editor: the plan's fields, validated on every edit, the unfinished campaigns Start
// continues, the devices line and Load/Save. The run display (progress, queue, banner, stop
// reasons) is in campaign_panel_run.cpp, the fields' help texts in plan_field_help.cpp.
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
#include <cmath>
#include <sstream>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/input/output_file.h"
#include "nf/ui/detail_message.h"
#include "plan_field_help.h"

namespace nf::ui {

namespace {
// The editor's column: wide enough for its labels and values, narrow enough that the queue beside
// it shows all its columns at 1280 px.
constexpr int kEditorMaxWidth = 420;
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

QString algorithmText(est::Algorithm a) {
  return QString::fromStdString(std::string(est::algorithmName(a)));
}

QDoubleSpinBox* numberField(double lo, double hi, int decimals, const QString& unit) {
  // The spin box's own range is wider than the plan allows, so an out-of-range value reaches the
  // plan's validator and its message (which names the allowed range) rather than being clamped.
  auto* f = new QDoubleSpinBox;
  f->setRange(lo, hi);
  f->setDecimals(decimals);
  f->setSuffix(" " + unit);
  f->setKeyboardTracking(true);
  return f;
}
}  // namespace

// --- CampaignPanel -----------------------------------------------------------------------------

void CampaignPanel::applyFieldHelp(QFormLayout* form) {
  for (const PlanFieldHelp& h : planFieldHelpTable()) {
    const std::string path = h.path;
    if (path == "campaign.algorithms") {
      for (auto& [a, box] : algorithm_boxes_) box->setToolTip(planFieldHelp(path));
      continue;
    }
    if (path.rfind("campaign.limits.", 0) == 0) continue;
    QWidget* w = fieldForPath(path);
    if (w == nullptr) continue;
    w->setToolTip(planFieldHelp(path));
    if (QWidget* label = form->labelForField(w)) label->setToolTip(planFieldHelp(path));
  }
  for (auto& [a, fields] : limit_fields_) {
    const std::string prefix = "campaign.limits." + std::string(est::algorithmName(a));
    fields.first->setToolTip(planFieldHelp(prefix + ".pass_deg"));
    fields.second->setToolTip(planFieldHelp(prefix + ".marginal_deg"));
  }
}

CampaignPanel::CampaignPanel(QWidget* parent) : QWidget(parent) {
  buildEditor();
  bench::CampaignPlan initial;
  initial.name = "new campaign";
  initial.azimuths_deg = {0.0, 90.0, 180.0, 270.0};
  setPlan(bench::campaignPlanFromJson(bench::campaignPlanToJson(initial)));
}

void CampaignPanel::buildEditor() {
  plan_box_ = new QGroupBox("Plan");
  auto* plan_box = plan_box_;
  auto* form = new QFormLayout(plan_box);
  form->setVerticalSpacing(3);  // every row in a 1280x800 window, no scrolling
  name_ = new QLineEdit;
  form->addRow("Name", name_);
  azimuths_ = new QLineEdit;
  azimuths_->setPlaceholderText("comma-separated, e.g. 0, 90, 180, 270");
  form->addRow("Azimuths [deg]", azimuths_);
  repeats_ = new QSpinBox;
  repeats_->setRange(0, 100000);
  repeats_->setSuffix(" ×");
  form->addRow("Repeats", repeats_);
  auto* algorithms = new QGridLayout;
  int box_slot = 0;
  for (est::Algorithm a : est::kAllAlgorithms) {
    auto* box = new QCheckBox(algorithmText(a));
    algorithm_boxes_[a] = box;
    // One a row: two a row made the editor too wide for the queue beside it at 1280 px.
    algorithms->addWidget(box, box_slot, 0);
    ++box_slot;
  }
  form->addRow("Algorithms", algorithms);
  settle_ = numberField(-1e6, 1e7, 1, "s");
  coarse_ = numberField(-1e6, 1e7, 1, "s");
  fine_ = numberField(-1e6, 1e7, 1, "s");
  form->addRow("Settle after move", settle_);
  form->addRow("Coarse alignment", coarse_);
  form->addRow("Fine alignment", fine_);
  rotation_rate_ = numberField(-1e4, 1e4, 2, "deg/s");
  form->addRow("Rotation rate", rotation_rate_);
  flip_time_ = numberField(-1e6, 1e7, 1, "s");
  flip_duration_ = numberField(-1e6, 1e7, 1, "s");
  // One field a row: side by side they were cut at the editor's width.
  form->addRow("Two-position flip at", flip_time_);
  form->addRow("Flip may take", flip_duration_);
  order_ = new QComboBox;
  order_->addItems({"interleaved", "shuffled", "sequential"});
  order_seed_ = new QSpinBox;
  order_seed_->setRange(0, 2147483647);
  form->addRow("Order", order_);
  form->addRow("Shuffle seed", order_seed_);
  max_attempts_ = new QSpinBox;
  max_attempts_->setRange(0, 100000);
  max_attempts_->setSuffix(" attempts");
  form->addRow("Attempts per trial", max_attempts_);

  limits_box_ = new QGroupBox("Acceptance limits |heading error|");
  auto* limits_box = limits_box_;
  auto* limits = new QGridLayout(limits_box);
  // Two algorithms a row, beside the queue: in the editor's column the limits made the form taller
  // than a 1280x800 window shows.
  limits->setContentsMargins(6, 2, 6, 2);
  limits->setVerticalSpacing(2);
  for (int half = 0; half < 2; ++half) {
    limits->addWidget(new QLabel("pass ≤"), 0, 3 * half + 1);
    limits->addWidget(new QLabel("marginal ≤"), 0, 3 * half + 2);
  }
  int slot = 0;
  for (est::Algorithm a : est::kAllAlgorithms) {
    auto* pass = numberField(-1e3, 1e3, 3, "deg");
    auto* marginal = numberField(-1e3, 1e3, 3, "deg");
    // The range's "-1000.000 deg" would set their width; a limit reads "0.300 deg".
    for (QDoubleSpinBox* f : {pass, marginal})
      f->setMinimumWidth(QFontMetrics(f->font()).horizontalAdvance("00.000 deg") + 30);
    limit_fields_[a] = {pass, marginal};
    const int row = 1 + slot / 2;
    const int column = 3 * (slot % 2);
    limits->addWidget(new QLabel(algorithmText(a)), row, column);
    limits->addWidget(pass, row, column + 1);
    limits->addWidget(marginal, row, column + 2);
    ++slot;
  }

  // One untitled row beside the queue: in the editor's column two more rows would not fit a
  // 1280x800 window, and a titled box took the queue two of its rows.
  lab_box_ = new QGroupBox;
  lab_box_->setFlat(true);
  auto* lab = new QHBoxLayout(lab_box_);
  lab->setContentsMargins(0, 0, 0, 0);
  bench_id_ = new QLineEdit;
  bench_id_->setPlaceholderText("the host name");
  publish_to_ = new QLineEdit;
  publish_to_->setPlaceholderText("postgresql://host/lab (no publishing when empty)");
  auto* bench_id_label = new QLabel("Lab: bench id");
  auto* publish_to_label = new QLabel("Publish to");
  bench_id_label->setBuddy(bench_id_);
  publish_to_label->setBuddy(publish_to_);
  bench_id_label->setToolTip(planFieldHelp("campaign.bench_id"));
  publish_to_label->setToolTip(planFieldHelp("campaign.publish_to"));
  lab->addWidget(bench_id_label);
  lab->addWidget(bench_id_, 1);
  lab->addWidget(publish_to_label);
  lab->addWidget(publish_to_, 3);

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
  {
    // Widths from the font: the header's own size hint or the widest value the column shows after
    // a run, whichever is wider, so nothing is elided; Detail takes the rest (its tooltip has all of
    // a long reason) and the columns fit the view at 1280x800 without a horizontal scroll.
    const QFontMetrics fm(queue_view_->font());
    const std::pair<int, const char*> widest[] = {{TrialQueueModel::kIndex, "9999"},
                                                  {TrialQueueModel::kAzimuth, "359.9"},
                                                  {TrialQueueModel::kAlgorithm, "continuous-ext"},
                                                  {TrialQueueModel::kRepeat, "99"},
                                                  {TrialQueueModel::kStatus, "completed"},
                                                  {TrialQueueModel::kAttempt, "9"},
                                                  {TrialQueueModel::kError, "-179.9999"},
                                                  {TrialQueueModel::kSigma, "99.9999"},
                                                  {TrialQueueModel::kVerdict, "marginal"}};
    for (const auto& [column, text] : widest) {
      const int cell = fm.horizontalAdvance(QString::fromUtf8(text)) + 12;
      queue_view_->setColumnWidth(column, std::max(cell, queue_view_->horizontalHeader()->sectionSizeHint(column)));
    }
  }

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
  left_scroll->setMinimumWidth(std::min(left_widget->sizeHint().width(), kEditorMaxWidth) + 20);
  left_scroll->setMaximumWidth(kEditorMaxWidth + 20);
  top->addWidget(left_scroll, 0);
  top->addLayout(right, 1);

  applyFieldHelp(form);

  auto revalidate = [this] {
    if (filling_) return;
    modified_ = true;
    validate();
  };
  connect(name_, &QLineEdit::textEdited, this, revalidate);
  connect(azimuths_, &QLineEdit::textEdited, this, revalidate);
  connect(bench_id_, &QLineEdit::textEdited, this, revalidate);
  connect(publish_to_, &QLineEdit::textEdited, this, revalidate);
  connect(repeats_, qOverload<int>(&QSpinBox::valueChanged), this, revalidate);
  connect(order_seed_, qOverload<int>(&QSpinBox::valueChanged), this, revalidate);
  connect(max_attempts_, qOverload<int>(&QSpinBox::valueChanged), this, revalidate);
  connect(order_, qOverload<int>(&QComboBox::currentIndexChanged), this, revalidate);
  for (auto& [a, box] : algorithm_boxes_) connect(box, &QCheckBox::toggled, this, revalidate);
  for (QDoubleSpinBox* f : {settle_, coarse_, fine_, rotation_rate_, flip_time_, flip_duration_}) {
    connect(f, qOverload<double>(&QDoubleSpinBox::valueChanged), this, revalidate);
  }
  for (auto& [a, fields] : limit_fields_) {
    connect(fields.first, qOverload<double>(&QDoubleSpinBox::valueChanged), this, revalidate);
    connect(fields.second, qOverload<double>(&QDoubleSpinBox::valueChanged), this, revalidate);
  }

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
  name_->setText(QString::fromStdString(plan.name));
  QStringList az;
  for (double a : plan.azimuths_deg) az << QString::number(a, 'g', 10);
  azimuths_->setText(az.join(", "));
  repeats_->setValue(plan.repeats);
  for (auto& [a, box] : algorithm_boxes_) {
    box->setChecked(std::find(plan.algorithms.begin(), plan.algorithms.end(), a) != plan.algorithms.end());
  }
  settle_->setValue(plan.durations.settle_s);
  coarse_->setValue(plan.durations.coarse_s);
  fine_->setValue(plan.durations.fine_s);
  rotation_rate_->setValue(plan.rotation_rate_deg_s);
  flip_time_->setValue(plan.two_position.flip_time_s);
  flip_duration_->setValue(plan.two_position.flip_duration_s);
  order_->setCurrentText(QString::fromStdString(std::string(bench::orderModeName(plan.order.mode))));
  order_seed_->setValue(static_cast<int>(plan.order.seed));
  max_attempts_->setValue(plan.max_attempts);
  bench_id_->setText(QString::fromStdString(plan.bench_id));
  publish_to_->setText(QString::fromStdString(plan.publish_to));
  for (auto& [a, fields] : limit_fields_) {
    const auto it = plan.limits.find(a);
    const bench::AcceptanceLimits l = it != plan.limits.end() ? it->second : bench::defaultLimits(a);
    fields.first->setValue(l.pass_deg);
    fields.second->setValue(l.marginal_deg);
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
  auto starts = [&](const char* prefix) { return path.rfind(prefix, 0) == 0; };
  if (starts("campaign.name")) return name_;
  if (starts("campaign.azimuths_deg")) return azimuths_;
  if (starts("campaign.repeats")) return repeats_;
  if (starts("campaign.algorithms")) return algorithm_boxes_.begin()->second->parentWidget();
  if (starts("campaign.durations.settle_s")) return settle_;
  if (starts("campaign.durations.coarse_s")) return coarse_;
  if (starts("campaign.durations.fine_s")) return fine_;
  if (starts("campaign.rotation_rate_deg_s")) return rotation_rate_;
  if (starts("campaign.two_position.flip_time_s")) return flip_time_;
  if (starts("campaign.two_position.flip_duration_s")) return flip_duration_;
  if (starts("campaign.order.seed")) return order_seed_;
  if (starts("campaign.order")) return order_;
  if (starts("campaign.max_attempts")) return max_attempts_;
  if (starts("campaign.bench_id")) return bench_id_;
  if (starts("campaign.publish_to")) return publish_to_;
  for (const auto& [a, fields] : limit_fields_) {
    const std::string prefix = "campaign.limits." + std::string(est::algorithmName(a));
    if (starts(prefix.c_str())) return path.find("marginal") != std::string::npos ? fields.second : fields.first;
  }
  return nullptr;
}

void CampaignPanel::validate() {
  nlohmann::json doc = base_;
  std::string field_error;  // an azimuth that is not even a number: the editor's own message
  doc["name"] = name_->text().toStdString();
  nlohmann::json az = nlohmann::json::array();
  const QStringList parts = azimuths_->text().split(',', Qt::SkipEmptyParts);
  for (int i = 0; i < parts.size(); ++i) {
    bool ok = false;
    const double v = parts[i].trimmed().toDouble(&ok);
    if (!ok && field_error.empty()) {
      field_error = "campaign.azimuths_deg[" + std::to_string(i) + "]: '" + parts[i].trimmed().toStdString() +
                    "' is not a number";
    }
    az.push_back(v);
  }
  doc["azimuths_deg"] = az;
  doc["repeats"] = repeats_->value();
  nlohmann::json algorithms = nlohmann::json::array();
  for (est::Algorithm a : est::kAllAlgorithms) {
    if (algorithm_boxes_.at(a)->isChecked()) algorithms.push_back(std::string(est::algorithmName(a)));
  }
  doc["algorithms"] = algorithms;
  doc["durations"]["settle_s"] = settle_->value();
  doc["durations"]["coarse_s"] = coarse_->value();
  doc["durations"]["fine_s"] = fine_->value();
  doc["rotation_rate_deg_s"] = rotation_rate_->value();
  doc["two_position"]["flip_time_s"] = flip_time_->value();
  doc["two_position"]["flip_duration_s"] = flip_duration_->value();
  doc["order"]["mode"] = order_->currentText().toStdString();
  doc["order"]["seed"] = order_seed_->value();
  doc["max_attempts"] = max_attempts_->value();
  nlohmann::json limits = nlohmann::json::object();
  for (const auto& [a, fields] : limit_fields_) {
    limits[std::string(est::algorithmName(a))] = {{"pass_deg", fields.first->value()},
                                                  {"marginal_deg", fields.second->value()}};
  }
  doc["limits"] = limits;
  // Empty is "not given": the plan then writes neither back, as it would for a file without them.
  for (const auto& [key, field] : {std::pair{"bench_id", bench_id_}, std::pair{"publish_to", publish_to_}}) {
    const std::string text = field->text().trimmed().toStdString();
    if (text.empty()) {
      doc.erase(key);
    } else {
      doc[key] = text;
    }
  }

  if (bad_field_ != nullptr) markInvalid(bad_field_, false);
  bad_field_ = nullptr;
  std::string message = field_error;
  std::string bad_path = field_error.empty() ? std::string() : "campaign.azimuths_deg";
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
  // An invalid plan has no trials: the last valid plan's queue would show values not being typed.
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
