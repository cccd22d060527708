// The main window's campaign run (main_window.cpp builds the window, its menus and its database
// views): what Start continues (the database's unfinished campaigns), the start itself with the
// unit dialog, the end of a run, and the stop for a signal.
#include <QAction>
#include <QApplication>
#include <QComboBox>
#include <QFileInfo>
#include <QStatusBar>
#include <QTabWidget>

#include <map>
#include <utility>

#include "nf/bench/operator_message.h"
#include "nf/bench/parameter_file.h"
#include "nf/bench/plan_file.h"
#include "nf/bench/resumable_campaigns.h"
#include "nf/ui/bench_worker.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/hardware_panel.h"
#include "nf/ui/live_panel.h"
#include "nf/ui/main_window.h"
#include "nf/ui/plots/analysis_panel.h"
#include "nf/ui/plots/results_panel.h"
#include "nf/ui/unit_dialog.h"
#include "open_for_reading.h"

namespace nf::ui {

std::string MainWindow::planDir() const {
  const QString path = campaign_->planPath();
  return bench::planDirOf(path.isEmpty() ? std::string() : QFileInfo(path).absoluteFilePath().toStdString());
}

void MainWindow::startCampaign() {
  if (campaign_->isRunning()) return;
  if (!campaign_->plan()) {
    notify("error", "Cannot start: " + campaign_->validationMessage());
    tabs_->setCurrentWidget(campaign_);
    return;
  }
  CampaignJob job;
  job.plan.plan = *campaign_->plan();
  // The database's own record decides what Start continues (a restart loses nothing): the campaign
  // chosen on the Campaign tab, run with its stored plan, as `nfbench run --resume --campaign-id`
  // would run it.
  std::optional<bench::ResumableCampaign> resume = campaign_->chosenResume();
  const bool simulated_run =
      options_.simulated || (job.plan.plan.devices.turntable.kind == bench::TurntableKind::kSimulated &&
                             job.plan.plan.devices.imu.kind == bench::ImuKind::kSimulated);
  using Prompt = MainWindowOptions::UnitPrompt;
  QString session_operator;
  const bool ask =
      options_.unit_prompt == Prompt::kAlways || (options_.unit_prompt == Prompt::kRealRuns && !simulated_run);
  if (ask && bench::hasUnits(resume ? resume->plan : job.plan.plan)) {
    if (!askUnits(job, resume, session_operator)) return;
  } else if (ask) {
    const bench::CampaignPlan& shown = resume ? resume->plan : job.plan.plan;
    const UnitUnderTestInfo from_plan{QString::fromStdString(shown.unit_under_test.model),
                                      QString::fromStdString(shown.unit_under_test.serial),
                                      QString::fromStdString(shown.operator_name)};
    UnitUnderTestInfo initial = UnitUnderTestDialog::initialValues(from_plan);
    if (resume) {
      // The unit is the campaign's; the operator is whoever is at the bench now.
      initial.model = from_plan.model;
      initial.serial = from_plan.serial;
      initial.operator_name = UnitUnderTestDialog::initialValues({}).operator_name;
      if (initial.operator_name.isEmpty()) initial.operator_name = from_plan.operator_name;
    }
    UnitUnderTestDialog dialog(initial, this);
    if (resume) dialog.setResuming(QString::fromStdString(bench::describeResumable(*resume)));
    if (dialog.exec() != QDialog::Accepted) {
      notify("info", "Start cancelled: the unit under test was not entered");
      return;
    }
    const UnitUnderTestInfo unit = dialog.info();
    UnitUnderTestDialog::remember(unit);
    session_operator = unit.operator_name;
    if (resume && dialog.newCampaignChosen()) {
      event_log_->append("info", QString("new campaign for another unit: %1 stays unfinished")
                                     .arg(QString::fromStdString(bench::describeResumable(*resume))));
      resume.reset();
    }
    if (!resume) {
      job.plan.plan.unit_under_test = {unit.model.toStdString(), unit.serial.toStdString()};
      job.plan.plan.operator_name = unit.operator_name.toStdString();
    }
    event_log_->append("info",
                       QString("unit under test: %1, serial %2; operator %3")
                           .arg(unit.model.isEmpty() ? QStringLiteral("model not given") : unit.model,
                                resume ? QString::fromStdString(resume->uut_serial) : unit.serial, unit.operator_name));
  }
  if (resume) {
    job.speed = job.plan.plan.devices.simulation.speed;
    job.plan.plan = resume->plan;
    job.resume = true;
    job.campaign_id = resume->id;
    // After a restart the queue knows nothing of the finished trials: the database's record
    // gives them back, so the resumed run's queue starts where the campaign stopped.
    try {
      const db::Store store = openForReading(db_path_);
      campaign_->queue()->setReport(bench::loadStoredReport(store, resume->id));
    } catch (const std::exception& e) {
      notify("error", QString("Cannot resume %1: %2")
                          .arg(QString::fromStdString(bench::describeResumable(*resume)), QString::fromUtf8(e.what())));
      return;
    }
    event_log_->append("resume", QString("resuming %1").arg(QString::fromStdString(bench::describeResumable(*resume))));
  }
  if (session_operator.isEmpty()) session_operator = QString::fromStdString(job.plan.plan.operator_name);
  operator_name_ = session_operator;
  job.plan.dir = planDir();
  job.db_path = db_path_.toStdString();
  job.force_simulated = options_.simulated;
  paused_ = false;
  worker_->setPaused(false);
  pause_action_->setText("Pause");
  {
    // The heading plot's reference line and pass band: known for a truth or surveyed reference;
    // a mean-of-trials reference exists only once the campaign ends.
    std::optional<double> reference;
    const bench::CampaignPlan& plan = job.plan.plan;
    if (plan.bench.reference == bench::ReferenceSource::kTruth) reference = plan.bench.table_heading_deg;
    if (plan.bench.reference == bench::ReferenceSource::kSurveyed) reference = plan.bench.surveyed_heading_deg;
    std::map<est::Algorithm, double> pass;
    for (const est::Algorithm a : plan.algorithms) {
      const auto it = plan.limits.find(a);
      pass[a] = (it != plan.limits.end() ? it->second : bench::defaultLimits(a)).pass_deg;
    }
    live_->setReference(reference, pass);
  }
  live_->clearTrial();
  // The campaign the operator's actions during the run belong to: a resumed one's id is known now;
  // a new one's when the runner has created it (0 until then: the database's latest, which it is).
  // (BenchWorker::started carries the planned trial count, once taken for this id: the e-stop's
  // line went to "campaign 4" and was refused, or to another campaign of that number.)
  running_campaign_id_ = job.resume && job.campaign_id ? static_cast<qint64>(*job.campaign_id) : 0;
  {
    // Several units: the Live tab's picker lists the run's units (the serials just entered); the
    // queue and the Live tab show the same unit.
    QStringList names;
    if (bench::hasUnits(job.plan.plan)) {
      for (const bench::UnitConfig& u : job.plan.plan.units)
        names << QString("%1 · %2").arg(names.size() + 1).arg(QString::fromStdString(u.serial));
    }
    live_->setUnits(names);
  }
  campaign_->onStarted(job.resume);
  campaign_->queue()->setUnitNames(job.plan.plan);
  campaign_->queue()->setShownUnit(live_->shownUnit());
  hardware_->setCampaignRunning(true);
  syncRunActions();
  tabs_->setCurrentWidget(live_);
  statusBar()->showMessage(
      job.resume ? QString("Resuming campaign %1...").arg(*job.campaign_id) : QString("Campaign started"), 5000);
  QMetaObject::invokeMethod(
      worker_, [w = worker_, job] { w->run(job); }, Qt::QueuedConnection);
}

bool MainWindow::askUnits(CampaignJob& job, std::optional<bench::ResumableCampaign>& resume,
                          QString& session_operator) {
  const bench::CampaignPlan& shown = resume ? resume->plan : job.plan.plan;
  // The operator is whoever is at the bench now; the units are the plan's (a resumed campaign's
  // own, read-only unless a new campaign is chosen).
  QString operator_name = UnitUnderTestDialog::initialValues({}).operator_name;
  if (operator_name.isEmpty()) operator_name = QString::fromStdString(shown.operator_name);
  UnitUnderTestDialog dialog(shown.units, operator_name, this);
  if (resume) dialog.setResuming(QString::fromStdString(bench::describeResumable(*resume)));
  if (dialog.exec() != QDialog::Accepted) {
    notify("info", "Start cancelled: the units under test were not entered");
    return false;
  }
  session_operator = dialog.info().operator_name;
  UnitUnderTestDialog::rememberOperator(session_operator);
  if (resume && dialog.newCampaignChosen()) {
    event_log_->append("info", QString("new campaign for other units: %1 stays unfinished")
                                   .arg(QString::fromStdString(bench::describeResumable(*resume))));
    resume.reset();
  }
  if (!resume) {
    try {
      bench::setUnitSerials(job.plan.plan, dialog.units(), "units under test");
    } catch (const std::exception& e) {
      notify("error", QString("Cannot start: %1").arg(QString::fromUtf8(e.what())));
      return false;
    }
    job.plan.plan.operator_name = session_operator.toStdString();
  }
  QStringList units;
  for (const bench::UnitConfig& u : (resume ? resume->plan : job.plan.plan).units) {
    units << QString("unit %1 %2 (%3)")
                 .arg(units.size() + 1)
                 .arg(QString::fromStdString(u.serial),
                      u.model.empty() ? QStringLiteral("model not given") : QString::fromStdString(u.model));
  }
  event_log_->append("info", QString("units under test: %1; operator %2").arg(units.join(", "), session_operator));
  return true;
}

void MainWindow::offerPlanToAnalysis() {
  if (!campaign_->plan()) return;
  try {
    // Offered, not forced: a form the operator has edited keeps its values ("Plan's values" takes
    // the offer). The plan's parameters file may be unreadable; the Campaign tab says so on Start.
    analysis_->offerPlanParameters(bench::planParameters(*campaign_->plan(), planDir()));
  } catch (const std::exception&) {
  }
}

void MainWindow::refreshResumable() {
  if (campaign_->isRunning()) return;
  std::vector<bench::ResumableCampaign> found;
  if (campaign_->plan() && QFileInfo(db_path_).isFile()) {
    try {
      const db::Store store = openForReading(db_path_);
      found = bench::resumableCampaigns(store, *campaign_->plan());
    } catch (const std::exception& e) {
      // Not an operator's action: the database's own refusal is shown when it is opened.
      event_log_->append("info", QString("Cannot look for unfinished campaigns in %1: %2").arg(db_path_, e.what()));
    }
  }
  campaign_->setResumable(found);
  showResumeQueue();
}

void MainWindow::showResumeQueue() {
  if (campaign_->isRunning()) return;
  const std::optional<bench::ResumableCampaign> chosen = campaign_->chosenResume();
  if (!chosen) {
    // A new campaign: the plan's trials, all pending; but the queue of a run that just ended keeps
    // its outcomes until the operator chooses.
    if (campaign_->plan() && campaign_->resumeChoice()->isVisibleTo(campaign_))
      campaign_->queue()->setPlan(*campaign_->plan());
    return;
  }
  // The queue shows what Start would continue: the chosen campaign's finished trials with their
  // values, the rest pending.
  try {
    const db::Store store = openForReading(db_path_);
    campaign_->queue()->setReport(bench::loadStoredReport(store, chosen->id));
  } catch (const std::exception& e) {
    event_log_->append("info", QString("Cannot show the trials of campaign %1: %2").arg(chosen->id).arg(e.what()));
  }
}

void MainWindow::shutDownForSignal(int signal_number) {
  const QString signal_name = QString::fromStdString(bench::signalName(signal_number));
  if (campaign_->isRunning()) {
    // Stored in the campaign's trail too: an auditor reads why the trial was aborted (a logout, a
    // shutdown, a terminal closed), not only that it was.
    logBenchAction(signal_name +
                       " received (a logout, a shutdown or a closed terminal): stopping the table "
                       "and aborting the running trial; the campaign stays resumable",
                   "abort");
    // The destructor waits for the worker, which stops the table and marks the trial aborted.
    worker_->requestAbort(signal_number);
  }
  saveGeometryForScreen();
  QApplication::exit(campaign_->isRunning() ? 1 : 0);
}

void MainWindow::onFinished(qint64 campaign_id, bool completed, const bench::StopCause& stop,
                            const std::shared_ptr<const bench::StoredReport>& report) {
  last_report_ = report;
  // The run has let the database go: the operator's actions during it join its trail.
  for (HeldEvent& e : held_events_) {
    if (e.campaign_id == 0) e.campaign_id = campaign_id;
  }
  storeOperatorEvents(std::exchange(held_events_, {}), false);
  campaign_->onFinished(completed, stop, report);
  syncRunActions();
  refreshResumable();
  hardware_->setCampaignRunning(false);
  live_->drain();
  live_->showRunEnded(completed ? QStringLiteral("campaign completed") : QStringLiteral("campaign stopped"));
  showStoredCampaign(campaign_id);
  // The Results tab opens on the unit the operator watched.
  results_->showUnit(live_->shownUnit());
  if (report) {
    // The analysis tab predicts what this plan's trials should achieve (its parameters, in SI),
    // unless the operator is working on parameters of their own there.
    try {
      if (analysis_->offerPlanParameters(bench::planParameters(report->plan, planDir()))) analysis_->recompute();
    } catch (const std::exception& e) {
      notify("error", QString("Analysis: %1").arg(e.what()));
    }
  }
  if (completed) {
    // The runner's own "campaign completed: n of m trials finished" is already in the event log.
    statusBar()->showMessage(QString("Campaign %1 completed").arg(campaign_id), 15000);
  } else {
    // In operator words, the runner's reason after it (the event log keeps both).
    const std::string why = bench::explainStopCause(stop, campaign_->tableSimulated()).oneLine();
    notify("pause", QString("Campaign %1 stopped: %2").arg(campaign_id).arg(QString::fromStdString(why)), 15000);
  }
  emit campaignEnded(completed);
}

}  // namespace nf::ui
