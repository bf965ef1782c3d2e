// The HDF5 files (io/): a run file written and read back (rows by bubble
// id, whatever the memory order), a checkpoint round trip, a failed job's
// file, and a sweep merge (what it copies, its status, and the same bytes
// when merged again).
#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include "foamjam/geometry/domain.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/io/sweep_merge.hpp"

using namespace foamjam;
namespace fs = std::filesystem;

namespace {

std::string tmp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("foamjam_test_h5md_" + std::to_string(::getpid()) + "_" + name)).string();
}

// Three bubbles stored in memory in the order of ids 2, 0, 1; the last one fixed.
Particles three() {
  Particles p;
  p.resize(3);
  p.n_mobile = 2;
  const std::uint32_t ids[3] = {2, 0, 1};
  for (std::size_t k = 0; k < 3; ++k) {
    p.id[k] = ids[k];
    p.x[k] = 10.0 + double(ids[k]);
    p.y[k] = 20.0 + double(ids[k]);
    p.vx[k] = 0.1 * double(ids[k]);
    p.vy[k] = -0.1 * double(ids[k]);
    p.fx[k] = p.fy[k] = 0;
    p.radius[k] = 1.0 + 0.1 * double(ids[k]);
  }
  return p;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// StateIO from lambdas, for checkpoint contents.
struct State final : StateIO {
  bool load = false;
  std::vector<double>* d = nullptr;
  std::vector<std::uint64_t>* u = nullptr;
  bool loading() const override { return load; }
  void io(const std::string& name, std::vector<double>& v) override { if (name == "d") d = &v; }
  void io(const std::string& name, std::vector<std::uint64_t>& v) override { if (name == "u") u = &v; }
};

}  // namespace

TEST_CASE("h5md: a frame, observables, parameters and analyses read back by bubble id") {
  const std::string path = tmp_path("run.h5");
  Particles p = three();
  {
    H5mdWriter w(path, true, Domain(40, 30).label(), p, R"({"seed": 3})");
    CHECK(h5_status(path) == "running");
    w.write_frame(0, 0.0, p);
    p.x[0] += 1;  // id 2 moves
    w.write_frame(10, 0.1, p);
    w.declare_observables({"a", "b"}, {"F0", "1"});
    w.append_observables(0, 0.0, {1.0, 2.0});
    w.append_observables(10, 0.1, {3.0, 4.0});
    w.set_parameter("F_p", 0.25);
    w.write_analysis("demo", "values", {1, 2, 3, 4, 5, 6}, {2, 3}, "1");
    w.set_analysis_attr("demo", "mean", 3.5);
    w.finish("complete");
  }
  CHECK(h5_status(path) == "complete");
  const auto pos = h5_read_doubles(path, "/particles/bubbles/position/value");  // [T][N][2]
  REQUIRE(pos.size() == 12);
  for (std::size_t id = 0; id < 3; ++id) {
    CHECK(pos[2 * id] == 10.0 + double(id));
    CHECK(pos[2 * id + 1] == 20.0 + double(id));
  }
  CHECK(pos[6 + 2 * 2] == 13.0);  // frame 1: id 2 moved
  CHECK(pos[6 + 0] == 10.0);
  CHECK(h5_read_doubles(path, "/particles/bubbles/position/step") == std::vector<double>{0, 10});
  CHECK(h5_read_doubles(path, "/particles/bubbles/radius") == std::vector<double>{1.0, 1.1, 1.2});
  CHECK(h5_read_doubles(path, "/particles/bubbles/fixed") == std::vector<double>{0, 1, 0});  // memory k = 2 (fixed) is id 1
  CHECK(h5_read_doubles(path, "/particles/bubbles/box/edges") == std::vector<double>{40, 30});
  CHECK(h5_read_doubles(path, "/observables/b/value") == std::vector<double>{2, 4});
  CHECK(h5_read_doubles(path, "/observables/a/time") == std::vector<double>{0, 0.1});
  CHECK(h5_read_string(path, "/parameters/scene") == R"({"seed": 3})");
  CHECK(h5_read_attr(path, "/parameters", "F_p") == "0.25");
  CHECK(h5_read_doubles(path, "/analysis/demo/values") == std::vector<double>{1, 2, 3, 4, 5, 6});
  CHECK(h5_read_attr(path, "/analysis/demo", "mean") == "3.5");
  CHECK(h5_exists(path, "/analysis/demo/values"));
  CHECK_FALSE(h5_exists(path, "/analysis/nothing/here"));
  CHECK(h5_list(path, "/observables").size() == 2);
  fs::remove(path);
}

TEST_CASE("h5md: a checkpoint holds the output so far plus the restart state, and reopens to go on") {
  const std::string path = tmp_path("ck.h5"), ckpt = tmp_path("ck.h5.ckpt"), copy = tmp_path("ck_copy.h5");
  Particles p = three();
  std::vector<double> saved_d = {1.5, -2.25, 1e-300};
  std::vector<std::uint64_t> saved_u = {0, 42, 0xffffffffffffffffull};
  {
    H5mdWriter w(path, true, Domain(40, 30).label(), p, "{}");
    w.declare_observables({"a"}, {"F0"});
    w.append_observables(0, 0.0, {7.0});
    w.snapshot(ckpt, [&](StateIO& a) {
      a.io("d", saved_d);
      a.io("u", saved_u);
    });
    w.append_observables(10, 0.1, {8.0});  // after the checkpoint: only in the output
    w.finish("complete");
  }
  CHECK_FALSE(h5_exists(path, "/checkpoint"));
  CHECK(h5_exists(ckpt, "/checkpoint"));
  CHECK(h5_read_doubles(ckpt, "/observables/a/value") == std::vector<double>{7.0});
  fs::copy_file(ckpt, copy, fs::copy_options::overwrite_existing);
  {
    H5mdWriter w(copy, H5mdWriter::Reopen{});
    std::vector<double> d;
    std::vector<std::uint64_t> u;
    w.load_checkpoint([&](StateIO& a) {
      CHECK(a.loading());
      a.io("d", d);
      a.io("u", u);
    });
    CHECK(d == saved_d);
    CHECK(u == saved_u);
    w.append_observables(10, 0.1, {8.0});
    w.finish("complete");
  }
  CHECK_FALSE(h5_exists(copy, "/checkpoint"));  // removed once loaded
  CHECK(h5_read_doubles(copy, "/observables/a/value") == h5_read_doubles(path, "/observables/a/value"));
  for (const auto& f : {path, ckpt, copy}) fs::remove(f);
}

TEST_CASE("h5md: a sweep merge copies finished jobs, skips missing ones, and writes the same bytes again") {
  const std::string a = tmp_path("job_a.h5"), b = tmp_path("job_b.h5"), missing = tmp_path("job_c.h5");
  const std::string out1 = tmp_path("merged1.h5"), out2 = tmp_path("merged2.h5");
  Particles p = three();
  {
    H5mdWriter w(a, true, Domain(40, 30).label(), p, R"({"seed": 1})");
    w.write_frame(0, 0.0, p);
    w.set_analysis_attr("jam", "jammed", 1.0);
    w.finish("complete");
  }
  h5_write_failed(b, R"({"seed": 2})", "it broke");
  CHECK(h5_status(b) == "failed");
  CHECK(h5_read_attr(b, "/", "foamjam_error") == "it broke");
  CHECK(h5_read_string(b, "/parameters/scene") == R"({"seed": 2})");
  fs::remove(missing);
  const std::vector<MergeJob> jobs = {{"job_a", a, R"({"alpha": 0})"}, {"job_b", b, R"({"alpha": 1})"},
                                      {"job_c", missing, R"({"alpha": 2})"}};
  for (const auto& out : {out1, out2}) {
    std::vector<JobDigest> got(3);
    h5_merge_jobs(out, R"({"sweep": true})", 3, [&](long k) { return jobs[std::size_t(k)]; },
                  [&](long k, const JobDigest& d) { got[std::size_t(k)] = d; }, "table text");
    CHECK(got[0].status == "complete");
    CHECK(got[0]["jammed"] == "1");
    CHECK(got[1].status == "failed");
    CHECK(got[1].error == "it broke");
    CHECK(got[2].status == "missing");
    CHECK_FALSE(got[2].finished);
  }
  CHECK(h5_status(out1) == "incomplete");  // a job is missing
  CHECK(h5_read_attr(out1, "/", "foamjam_kind") == "sweep");
  CHECK(h5_exists(out1, "/jobs/job_a/particles/bubbles/position/value"));
  CHECK(h5_read_attr(out1, "/jobs/job_b", "foamjam_error") == "it broke");
  CHECK(h5_read_attr(out1, "/jobs/job_a", "axes") == R"({"alpha": 0})");
  CHECK_FALSE(h5_exists(out1, "/jobs/job_c"));
  CHECK(h5_read_string(out1, "/sweep/summary_csv") == "table text");
  CHECK(h5_read_doubles(out1, "/jobs/job_a/particles/bubbles/position/value") ==
        h5_read_doubles(a, "/particles/bubbles/position/value"));
  CHECK(bytes_of(out1) == bytes_of(out2));  // no timestamps: a re-merge is byte-identical
  for (const auto& f : {a, b, out1, out2}) fs::remove(f);
}
