// METIS and the run's SIGTERM handler (issue 21): METIS's GKlib traps SIGTERM while it runs and
// used to leave the run's handler behind with System V semantics (one delivery, then SIG_DFL), so
// a second SIGTERM after a repartition killed the rank. A SIGTERM that arrives inside METIS must
// neither fail the partition nor be lost.
#include "dem/parallel/decomposition.hpp"

#include <gtest/gtest.h>
#include <metis.h>

#include <atomic>
#include <csignal>
#include <ctime>
#include <sys/syscall.h>
#include <unistd.h>
#include <vector>

namespace {

std::atomic<int> g_caught{0};
extern "C" void count_signal(int) { g_caught.fetch_add(1); }

struct CountingHandler {
  struct sigaction previous {};
  CountingHandler() {
    struct sigaction action = {};
    action.sa_handler = count_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction(SIGTERM, &action, &previous);
    g_caught = 0;
  }
  ~CountingHandler() { sigaction(SIGTERM, &previous, nullptr); }
};

// 16^3 blocks with uneven weights: METIS runs for a few milliseconds.
dem::par::BlockGrid test_grid(std::vector<std::int64_t>& weights) {
  const dem::par::BlockGrid grid =
      dem::par::BlockGrid::make({0, 0, 0}, {1, 1, 1}, 1.0 / 16, 1 << 20, {false, false, false});
  weights.resize(grid.count());
  for (std::int64_t b = 0; b < grid.count(); ++b) weights[b] = 1 + (b * 7919) % 13;
  return grid;
}

}  // namespace

TEST(PartitionSignals, HandlerKeptWithItsFlagsAfterMetis) {
  CountingHandler handler;
  std::vector<std::int64_t> weights;
  const dem::par::BlockGrid grid = test_grid(weights);
  std::vector<int> owner;
  ASSERT_EQ(dem::par::metis_partition(grid, weights, 4, owner), METIS_OK);
  struct sigaction now = {};
  sigaction(SIGTERM, nullptr, &now);
  EXPECT_EQ(now.sa_handler, &count_signal);
  EXPECT_EQ(now.sa_flags & SA_RESETHAND, 0) << "the handler would be reset at its first delivery";
  for (int k = 0; k < 3; ++k) std::raise(SIGTERM);  // with SA_RESETHAND the second one kills
  EXPECT_EQ(g_caught.load(), 3);
}

TEST(PartitionSignals, SigtermDuringMetisNeitherFailsNorIsLost) {
  std::vector<std::int64_t> weights;
  const dem::par::BlockGrid grid = test_grid(weights);
  std::vector<int> reference;
  ASSERT_EQ(dem::par::metis_partition(grid, weights, 4, reference), METIS_OK);

  CountingHandler handler;
  // A SIGTERM to this thread every 10 ms while METIS runs again and again (to the thread: MPI's
  // threads in this test do not block it, as ballast_dem's do, and would take a signal sent to the
  // process while METIS holds it).
  timer_t timer;
  struct sigevent event = {};
  event.sigev_notify = SIGEV_THREAD_ID;
  event._sigev_un._tid = (pid_t)syscall(SYS_gettid);
  event.sigev_signo = SIGTERM;
  ASSERT_EQ(timer_create(CLOCK_MONOTONIC, &event, &timer), 0);
  struct itimerspec period = {};
  period.it_value.tv_nsec = 10'000'000;
  period.it_interval.tv_nsec = 10'000'000;
  ASSERT_EQ(timer_settime(timer, 0, &period, nullptr), 0);
  int failed = 0, different = 0;
  const int calls = 200;
  for (int k = 0; k < calls; ++k) {
    std::vector<int> owner;
    if (dem::par::metis_partition(grid, weights, 4, owner) != METIS_OK) ++failed;
    else if (owner != reference) ++different;
  }
  timer_delete(timer);
  EXPECT_EQ(failed, 0) << "a SIGTERM inside METIS failed the partition";
  EXPECT_EQ(different, 0);
  EXPECT_GT(g_caught.load(), 0) << "no SIGTERM reached the run's handler";
}
