// Topological neighbour changes (T1s) of the power triangulation (CGAL, analysis/triangulation.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/analysis/triangulation.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

// Topological neighbour changes: the power triangulation of all bubbles
// (fixed ones bound it) every `every` steps, its edges between two mobile
// bubbles by id, compared with the previous triangulation's. A T1 is one
// flip: one pair lost, one formed; `changes` = (lost + formed) / 2, which
// counts flips exactly when the number of edges does not change.
class NeighbourChanges final : public Analysis {
 public:
  NeighbourChanges(const NeighbourChangesSpec& s, const AnalysisContext& c) : s_(s), c_(c) {}
  std::string name() const override { return "neighbour_changes"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    NeighbourInput in;
    in.x = p.x.data(); in.y = p.y.data(); in.r = p.radius.data(); in.id = p.id.data();
    in.n = p.size(); in.n_counted = p.n_mobile;
    in.Lx = sys.domain.Lx; in.Ly = sys.domain.Ly; in.periodic_y = sys.domain.periodic_y;
    NeighbourEdges e = power_neighbours(in);
    n_mobile_ = double(p.n_mobile);
    hidden_ = std::max(hidden_, double(e.hidden));
    if (have_prev_) {
      const EdgeChanges c = compare_edges(prev_, e.keys);
      time_.push_back(t);
      lost_.push_back(double(c.lost));
      formed_.push_back(double(c.formed));
      changes_.push_back(0.5 * double(c.lost + c.formed));
      neighbours_.push_back(double(e.keys.size()));
    }
    prev_.swap(e.keys);
    have_prev_ = true;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "time", time_, {n}, "tau");
    w.write_analysis(name(), "lost", lost_, {n}, "neighbour pairs per comparison");
    w.write_analysis(name(), "formed", formed_, {n}, "neighbour pairs per comparison");
    w.write_analysis(name(), "changes", changes_, {n}, "(lost + formed) / 2 per comparison (flips)");
    w.write_analysis(name(), "neighbour_pairs", neighbours_, {n}, "pairs of mobile neighbours");
    std::vector<double> whole(changes_.size());
    for (std::size_t k = 0; k < whole.size(); ++k) whole[k] = std::round(changes_[k]);
    write_count_histogram(w, name(), whole, "changes per comparison (rounded)");
    double m, sd, mp, sp;
    mean_std(changes_, m, sd);
    mean_std(neighbours_, mp, sp);
    const double interval = double(s_.every) * c_.dt;
    w.set_analysis_attr(name(), "mean_changes", n ? m : 0.0);
    w.set_analysis_attr(name(), "std_changes", n > 1 ? sd : 0.0);
    w.set_analysis_attr(name(), "rate_per_step", n ? m / double(s_.every) : 0.0);
    w.set_analysis_attr(name(), "rate_per_bubble_per_tau", n && n_mobile_ > 0 ? m / (n_mobile_ * interval) : 0.0);
    w.set_analysis_attr(name(), "mean_neighbours", n && n_mobile_ > 0 ? 2.0 * mp / n_mobile_ : 0.0);
    w.set_analysis_attr(name(), "hidden_max", hidden_);
    w.set_analysis_attr(name(), "comparisons", double(n));
    std::ostringstream par;
    par << "{\"every\": " << s_.every << "}";
    w.set_analysis_attr(name(), "parameters", par.str());
  }

 private:
  NeighbourChangesSpec s_;
  AnalysisContext c_;
  std::vector<std::uint64_t> prev_;
  bool have_prev_ = false;
  double n_mobile_ = 0, hidden_ = 0;
  std::vector<double> time_, lost_, formed_, changes_, neighbours_;

 public:
  void state(StateIO& a) override {
    a.io("prev", prev_); a.io("have_prev", have_prev_); a.io("n_mobile", n_mobile_); a.io("hidden", hidden_);
    a.io("time", time_); a.io("lost", lost_); a.io("formed", formed_); a.io("changes", changes_);
    a.io("neighbour_pairs", neighbours_);
  }
};

}  // namespace

std::unique_ptr<Analysis> make_neighbour_changes(const NeighbourChangesSpec& s, const AnalysisContext& c) {
  return std::make_unique<NeighbourChanges>(s, c);
}

extern const StoredForm kNeighbourChangesForm{"/analysis/neighbour_changes", [](const StoredGroup& g, const Scene&) {
  auto at = [&](const char* k) { return g.attr(k); };
  std::printf("    neighbour changes (power triangulation) per comparison: mean %s, std %s over %s comparisons\n",
              at("mean_changes").c_str(), at("std_changes").c_str(), at("comparisons").c_str());
  std::printf("    %s per step, %s per bubble per tau; mean mobile neighbours %s\n", at("rate_per_step").c_str(),
              at("rate_per_bubble_per_tau").c_str(), at("mean_neighbours").c_str());
}, {{"neighbour_changes", "rate_per_step"}}};

}  // namespace foamjam
