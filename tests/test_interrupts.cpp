// Interrupts: SIGINT/SIGTERM set interrupt_flag(), and every long loop
// stops at its next poll with a message naming the stage, what the output
// keeps and what --resume would do. Here the flag is set directly (by the
// test, or by a thread watching the run's files); tests/cli/test_interrupts.sh
// sends real signals to the command line.
#include <doctest/doctest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "foamjam/core/error.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/io/sweep_merge.hpp"
#include "foamjam/sim/time_loop.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"
#include "helpers.hpp"

using namespace foamjam;
namespace fs = std::filesystem;

namespace {

// The interrupt flag set for a scope, as the signal handler sets it.
struct Flagged {
  Flagged() { interrupt_flag().store(true); }
  ~Flagged() { interrupt_flag().store(false); }
};

// Sets the flag once `path` exists (a run's .part or checkpoint), from
// another thread, as a signal would arrive while the run goes on.
class FlagWhenExists {
 public:
  explicit FlagWhenExists(const std::string& path)
      : t_([this, path] {
          while (!stop_ && !fs::exists(path)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
          if (!stop_) interrupt_flag().store(true);
        }) {}
  ~FlagWhenExists() {
    stop_ = true;
    t_.join();
    interrupt_flag().store(false);
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread t_;
};

std::string tmp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("foamjam_interrupts_" + std::to_string(getpid()) + "_" + name)).string();
}

void remove_outputs(const std::string& out) {
  for (const std::string& f : {out, part_path(out), checkpoint_path(out), checkpoint_path(out) + ".tmp"}) fs::remove(f);
}

Scene small() { return load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json"); }

// The number after `key` in `text` (-1: not there).
long number_after(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  return at == std::string::npos ? -1 : std::stol(text.substr(at + key.size()));
}

}  // namespace

TEST_CASE("interrupts: FIRE stops at its next iteration and says where") {
  System sys = build_system(small());
  Flagged f;
  CHECK_THROWS_WITH_AS(minimize_fire(sys, 1e-10, 100000),
                       doctest::Contains("FIRE minimisation was interrupted at iteration 1 of at most 100000"),
                       Interrupted);
}

TEST_CASE("interrupts: the time loop stops before its first step when the signal came before it") {
  Prepared pr = prepare_scene(small());
  LoopSpec ls;
  ls.to = 10;
  ls.context = "probe: ";
  long at = -1;
  Flagged f;
  CHECK_THROWS_WITH_AS(run_loop(pr.sys, *pr.integrator, {}, ls, &at), doctest::Contains("probe: interrupted at step 0"),
                       Interrupted);
  CHECK(at == 0);
}

TEST_CASE("interrupts: the time loop polls at least every 2^20 bubble-steps") {
  CHECK(poll_steps(300) == 256);
  CHECK(poll_steps(4096) == 256);
  CHECK(poll_steps(4097) == 128);
  CHECK(poll_steps(30000) == 32);
  CHECK(poll_steps(std::size_t(1) << 20) == 1);
  CHECK(poll_steps(50000000) == 1);
}

TEST_CASE("interrupts: a run, an unjam search and a ramp stopped in their preparation write nothing") {
  const Scene s = small();
  const std::string out = tmp_path("prep.h5");
  remove_outputs(out);
  RunOptions o;
  o.output = out;
  {
    Flagged f;
    CHECK_THROWS_WITH_AS(run_scene(s, o), doctest::Contains("nothing was written"), Interrupted);
    CHECK_THROWS_WITH_AS(run_unjam(s, UnjamOptions{}, out, false), doctest::Contains("nothing was written"),
                         Interrupted);
    CHECK_THROWS_WITH_AS(run_ramp(s, RampOptions{}, out, false), doctest::Contains("nothing was written"), Interrupted);
  }
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(part_path(out)));
  CHECK_FALSE(fs::exists(checkpoint_path(out)));
  // With --force an existing output stays as it was.
  h5_write_failed(out, scene_to_json(s), "an earlier run");
  o.overwrite = true;
  {
    Flagged f;
    CHECK_THROWS_WITH_AS(run_scene(s, o), doctest::Contains(("; " + out + " is as it was").c_str()), Interrupted);
  }
  CHECK(h5_status(out) == "failed");
  CHECK_FALSE(fs::exists(part_path(out)));
  remove_outputs(out);
}

TEST_CASE("interrupts: a run without checkpoints says that --resume would start over and needs --force") {
  Scene s = small();
  const std::string out = tmp_path("nockpt.h5");
  remove_outputs(out);
  RunOptions o;
  o.output = out;
  o.steps = 1000000;  // ~20 s uninterrupted: the flag comes long before the end
  std::string msg;
  {
    FlagWhenExists flag(part_path(out));
    try {
      run_scene(s, o);
    } catch (const Interrupted& e) {
      msg = e.what();
    }
  }
  INFO(msg);
  CHECK(msg.find(out + " keeps everything written up to it (status interrupted); there is no checkpoint "
                       "(output.checkpoint_every is 0), so --resume would start over from step 0, and it replaces " +
                 out + " only with --force") != std::string::npos);
  CHECK(h5_status(out) == "interrupted");
  CHECK(h5_read_root_attr(out, "foamjam_error") == msg);
  // --resume refuses to replace it; with --force it starts over.
  o.steps = 20;
  o.resume = true;
  CHECK_THROWS_WITH_AS(run_scene(s, o),
                       doctest::Contains(("--resume: got \"" + out + "\" (status interrupted); there is no checkpoint " +
                                          checkpoint_path(out) + " to continue from")
                                             .c_str()),
                       InputError);
  CHECK(h5_status(out) == "interrupted");
  o.overwrite = true;
  const RunSummary r = run_scene(s, o);
  CHECK(r.started_over);
  CHECK(r.resumed_from == -1);
  CHECK(r.steps_run == 20);
  CHECK(h5_status(out) == "complete");
  remove_outputs(out);
}

TEST_CASE("interrupts: with a checkpoint the message names its step, and the resumed run reports its own work") {
  Scene s = small();
  s.output.checkpoint_every = 1000;
  const std::string out = tmp_path("ckpt.h5");
  remove_outputs(out);
  RunOptions o;
  o.output = out;
  o.steps = 40000;  // ~1-2 s; the first checkpoint comes at step 1000
  std::string msg;
  {
    FlagWhenExists flag(checkpoint_path(out));
    try {
      run_scene(s, o);
    } catch (const Interrupted& e) {
      msg = e.what();
    }
  }
  INFO(msg);
  const long k = number_after(msg, "run again with --resume to continue from step ");
  REQUIRE(k >= 1000);
  CHECK(k % 1000 == 0);
  CHECK(msg.find("(the checkpoint " + checkpoint_path(out) + ")") != std::string::npos);
  CHECK(long(h5_read_doubles(checkpoint_path(out), "/checkpoint/step").at(0)) == k);
  // The resumed run: no preparation, and only the steps after k.
  o.resume = true;
  const RunSummary r = run_scene(s, o);
  CHECK(r.resumed_from == k);
  CHECK(r.prepare.iterations == 0);
  CHECK(r.steps == 40000);
  CHECK(r.steps_run == 40000 - k);
  CHECK_FALSE(r.started_over);
  CHECK(h5_status(out) == "complete");
  CHECK_FALSE(fs::exists(checkpoint_path(out)));
  remove_outputs(out);
}

TEST_CASE("interrupts: a fresh run replaces the checkpoint of an unfinished one only with --force") {
  const Scene s = small();
  const std::string out = tmp_path("stale.h5");
  remove_outputs(out);
  { std::ofstream(checkpoint_path(out)) << "a checkpoint"; }
  RunOptions o;
  o.output = out;
  o.steps = 20;
  CHECK_THROWS_WITH_AS(run_scene(s, o),
                       doctest::Contains(("-o/--output: got \"" + out + "\"; has a checkpoint " + checkpoint_path(out) +
                                          " of an unfinished run; pass --resume to continue from it or --force")
                                             .c_str()),
                       InputError);
  CHECK(fs::exists(checkpoint_path(out)));
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(part_path(out)));
  o.overwrite = true;
  run_scene(s, o);
  CHECK(h5_status(out) == "complete");
  CHECK_FALSE(fs::exists(checkpoint_path(out)));
  remove_outputs(out);
}
