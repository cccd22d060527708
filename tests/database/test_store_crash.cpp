// Crash safety: a child process writing trials is killed with SIGKILL at arbitrary points; every
// time, the file passes PRAGMA integrity_check, each finished trial has all of its data, no other
// trial has any, and resuming finishes every planned trial exactly once.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::ScratchDir;
using testing::sampleRecord;

constexpr int kTrials = 24;
constexpr std::size_t kSamples = 3000;  // 5 chunks of 600
constexpr std::size_t kSeries = 30;

// Runs the campaign's pending trials in this process, as a resuming runner would; writes one byte
// to `progress_fd` after each committed trial (if >= 0).
void runPending(const std::string& path, RowId campaign, int progress_fd) {
  Store s = Store::open(path);
  for (const TrialRow& t : s.pendingTrials(campaign)) {
    s.markRunning(t.id, t.attempts + 1);
    s.finishTrial(sampleRecord(t.id, t.index, kSamples, kSeries));
    if (progress_fd >= 0) {
      const char b = 'x';
      if (::write(progress_fd, &b, 1) != 1) ::_exit(3);
    }
  }
}

std::int64_t countRows(SQLite::Database& db, const char* sql, RowId id) {
  SQLite::Statement st(db, sql);
  st.bind(1, id);
  st.executeStep();
  return st.getColumn(0).getInt64();
}

// Everything a finished trial must have, and nothing for the others.
void checkConsistent(const std::string& path, RowId campaign, int* finished_out) {
  Store s = Store::open(path);
  ASSERT_EQ(s.integrityCheck(), "ok");
  SQLite::Database raw(path, SQLite::OPEN_READONLY);
  int finished = 0;
  for (const TrialRow& t : s.trials(campaign)) {
    const auto series = countRows(raw, "SELECT count(*) FROM trial_series WHERE trial_id = ?", t.id);
    const auto chunks = countRows(raw, "SELECT count(*) FROM imu_recordings WHERE trial_id = ?", t.id);
    const auto logs = countRows(raw, "SELECT count(*) FROM trial_bus_logs WHERE trial_id = ?", t.id);
    const auto events = countRows(raw, "SELECT count(*) FROM events WHERE trial_id = ?", t.id);
    if (t.status == TrialStatus::Finished) {
      ++finished;
      ASSERT_EQ(series, static_cast<std::int64_t>(kSeries)) << "trial " << t.index;
      ASSERT_EQ(chunks, 5) << "trial " << t.index;
      ASSERT_EQ(logs, 1);
      ASSERT_EQ(events, 1);
      const auto want = sampleRecord(t.id, t.index, kSamples, kSeries);
      const auto got = s.readRecording(t.id);
      ASSERT_EQ(got.size(), kSamples);
      EXPECT_NEAR(got.back().dv.x(), want.raw_samples.back().dv.x(), 0.5e-9 + 1e-18);
      EXPECT_EQ(s.trialResult(t.id)->notes, want.result.notes);
    } else {
      ASSERT_NE(t.status, TrialStatus::Failed);
      ASSERT_EQ(series + chunks + logs + events, 0) << "trial " << t.index << " has partial data";
      ASSERT_FALSE(s.trialResult(t.id));
    }
  }
  *finished_out = finished;
}

TEST(StoreCrash, KilledWritersLoseAndDuplicateNothing) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  RowId campaign = 0;
  {
    Store s = Store::open(path);
    campaign = s.createCampaign(testing::sampleCampaign());
    s.insertPlannedTrials(campaign, testing::samplePlan(kTrials));
  }
  int finished = 0;
  // Kill after 2, 3 and 4 more commits: the child is then somewhere inside the next trial
  // (encoding, in the transaction, or committing), a different place each round.
  for (int round = 0; round < 3; ++round) {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      try {
        runPending(path, campaign, fds[1]);
      } catch (...) {
        ::_exit(2);
      }
      ::_exit(0);
    }
    ::close(fds[1]);
    const int wait_for = 2 + round;
    for (int got = 0; got < wait_for;) {
      char b;
      const ssize_t n = ::read(fds[0], &b, 1);
      ASSERT_EQ(n, 1) << "child stopped early";
      ++got;
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(fds[0]);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

    const int before = finished;
    checkConsistent(path, campaign, &finished);
    EXPECT_GE(finished, before + wait_for) << "committed trials were lost";
    if (HasFatalFailure()) return;
  }
  ASSERT_LT(finished, kTrials) << "the kills must have interrupted the campaign";
  {
    // A trial interrupted while 'running' is offered again on resume.
    Store s = Store::open(path);
    const auto pending = s.pendingTrials(campaign);
    EXPECT_EQ(static_cast<int>(pending.size()), kTrials - finished);
  }
  runPending(path, campaign, -1);
  checkConsistent(path, campaign, &finished);
  EXPECT_EQ(finished, kTrials);
  SQLite::Database raw(path, SQLite::OPEN_READONLY);
  EXPECT_EQ(countRows(raw, "SELECT count(*) FROM trials WHERE campaign_id = ?", campaign), kTrials);
  EXPECT_EQ(countRows(raw, "SELECT count(DISTINCT trial_index) FROM trials WHERE campaign_id = ?", campaign), kTrials);
}

}  // namespace
}  // namespace nf::db
