// Crash safety: a child process writing trials is killed with SIGKILL at arbitrary points; every
// time, the file passes PRAGMA integrity_check, each finished trial has all of its data, no other
// trial has any, and resuming finishes every planned trial exactly once.
#include <gtest/gtest.h>
#include <signal.h>  // NOLINT(modernize-deprecated-headers): kill() is POSIX, declared by <signal.h> only
#include <sys/wait.h>
#include <unistd.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::sampleRecord;
using testing::ScratchDir;

constexpr int kTrials = 24;
constexpr std::size_t kSamples = 3000;  // 5 chunks of 600
constexpr std::size_t kSeries = 30;

// Runs the campaign's pending trials in this process, as a resuming runner would. With fds >= 0
// it reads one token from `token_fd` before each trial (so a round can never run away and finish
// the campaign before the kill) and writes one byte to `progress_fd` after each commit.
void runPending(const std::string& path, RowId campaign, int token_fd, int progress_fd) {
  Store s = Store::open(path);
  for (const TrialRow& t : s.pendingTrials(campaign)) {
    char b = 0;
    if (token_fd >= 0 && ::read(token_fd, &b, 1) != 1) ::_exit(4);
    s.markRunning(t.id, t.attempts + 1);
    s.finishTrial(sampleRecord(t.id, t.index, kSamples, kSeries));
    if (progress_fd >= 0 && ::write(progress_fd, &b, 1) != 1) ::_exit(3);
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
    if (t.status == TrialStatus::kFinished) {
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
      ASSERT_NE(t.status, TrialStatus::kFailed);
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
  // Each round lets the child start `commits + 1` trials and kills it once `commits` are
  // committed: it is then inside the next trial (encoding, in the transaction, committing) or,
  // if it was quick, waiting between trials. The place differs from round to round.
  for (int round = 0; round < 3; ++round) {
    const int commits = 2 + round;
    int progress[2];
    int tokens[2];
    ASSERT_EQ(::pipe(progress), 0);
    ASSERT_EQ(::pipe(tokens), 0);
    const std::string go(static_cast<std::size_t>(commits + 1), 'g');
    ASSERT_EQ(::write(tokens[1], go.data(), go.size()), static_cast<ssize_t>(go.size()));
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(progress[0]);
      ::close(tokens[1]);
      try {
        runPending(path, campaign, tokens[0], progress[1]);
      } catch (...) {
        ::_exit(2);
      }
      ::_exit(0);
    }
    ::close(progress[1]);
    ::close(tokens[0]);
    for (int got = 0; got < commits; ++got) {
      char b;
      ASSERT_EQ(::read(progress[0], &b, 1), 1) << "child stopped early";
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(progress[0]);
    ::close(tokens[1]);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

    const int before = finished;
    checkConsistent(path, campaign, &finished);
    if (HasFatalFailure()) return;
    EXPECT_GE(finished, before + commits) << "committed trials were lost";
    EXPECT_LE(finished, before + commits + 1);
  }
  ASSERT_LT(finished, kTrials) << "the kills must have interrupted the campaign";
  {
    // A trial interrupted while 'running' is offered again on resume.
    Store s = Store::open(path);
    const auto pending = s.pendingTrials(campaign);
    EXPECT_EQ(static_cast<int>(pending.size()), kTrials - finished);
  }
  runPending(path, campaign, -1, -1);
  checkConsistent(path, campaign, &finished);
  EXPECT_EQ(finished, kTrials);
  SQLite::Database raw(path, SQLite::OPEN_READONLY);
  EXPECT_EQ(countRows(raw, "SELECT count(*) FROM trials WHERE campaign_id = ?", campaign), kTrials);
  EXPECT_EQ(countRows(raw, "SELECT count(DISTINCT trial_index) FROM trials WHERE campaign_id = ?", campaign), kTrials);
}

}  // namespace
}  // namespace nf::db
