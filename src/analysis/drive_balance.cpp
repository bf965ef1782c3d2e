// The drive a run applied and the force its walls and obstacle took (/drive, /obstacle), built for every driven run.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

// Sums at the observables cadence over the measured window; the run's
// observables hold the time series (driven_bubbles, drive_force, drive_F_d,
// wall_force_x).
class DriveBalanceAnalysis final : public Analysis {
 public:
  DriveBalanceAnalysis(const AnalysisContext& c, double nominal, double unit, bool obstacle) : c_(c), unit_(unit) {
    b_.nominal = nominal;
    b_.obstacle = obstacle;
  }
  std::string name() const override { return "drive"; }
  long next_sample(long step) const override { return next_multiple(step, c_.observables_every); }
  void sample(long, double, const System&, const Energies* e) override {
    if (!e) return;
    force_ += e->drive.force;
    wall_ += e->boundary.wall_fx;
    driven_ += double(e->drive.driven);
    drag_ += e->boundary.obstacle_fx;
    lift_ += e->boundary.obstacle_fy;
    n_ += 1;
  }
  void finish(long, double, const System&) override {
    b_.samples = long(n_);
    if (n_ > 0) {
      b_.realised = force_ / n_ / unit_;
      b_.wall = wall_ / n_ / unit_;
      b_.driven = driven_ / n_;
      if (b_.obstacle) {
        b_.drag = drag_ / n_;
        b_.lift = lift_ / n_;
        b_.drag_share = drag_ / force_;
      }
    }
  }
  // Under /drive and /obstacle (not /analysis: the scene did not name them).
  void write(H5mdWriter& w) const override {
    w.set_group_attr("drive", "F_d_nominal", b_.nominal);
    w.set_group_attr("drive", "F_d_realised", b_.realised);
    w.set_group_attr("drive", "F_d_wall", b_.wall);
    w.set_group_attr("drive", "realised_fraction", b_.ratio());
    w.set_group_attr("drive", "driven_mean", b_.driven);
    w.set_group_attr("drive", "samples", double(b_.samples));
    w.set_group_attr("drive", "depleted", b_.depleted() ? 1.0 : 0.0);
    w.set_group_attr("drive", "unit", unit_);  // F0 Ly: a force of F_d = 1
    // The obstacle's force in F0, as its observables (one normalisation
    // for the same quantity), with its share of the drive beside it.
    if (b_.obstacle) {
      w.set_group_attr("obstacle", "drag", b_.drag);
      w.set_group_attr("obstacle", "lift", b_.lift);
      w.set_group_attr("obstacle", "drag_share", b_.drag_share);
      w.set_group_attr("obstacle", "samples", double(b_.samples));
      w.set_group_attr("obstacle", "unit", "F0");
    }
  }
  const DriveBalance& balance() const { return b_; }
  void state(StateIO& a) override {
    a.io("force", force_); a.io("wall", wall_); a.io("driven", driven_); a.io("n", n_);
    if (b_.obstacle) { a.io("drag", drag_); a.io("lift", lift_); }
  }

 private:
  AnalysisContext c_;
  double unit_;
  double force_ = 0, wall_ = 0, driven_ = 0, n_ = 0, drag_ = 0, lift_ = 0;
  DriveBalance b_;
};

}  // namespace

std::unique_ptr<Analysis> make_drive_balance(const AnalysisContext& ctx, double F_d_nominal, double drive_unit,
                                             bool obstacle) {
  return std::make_unique<DriveBalanceAnalysis>(ctx, F_d_nominal, drive_unit, obstacle);
}

DriveBalance drive_balance(const std::vector<std::unique_ptr<Analysis>>& analyses) {
  for (const auto& a : analyses)
    if (const auto* d = dynamic_cast<const DriveBalanceAnalysis*>(a.get())) return d->balance();
  return {};
}

// /drive and /obstacle as `analyze` and the sweep summary read them.
extern const StoredForm kDriveForm{"/drive", [](const StoredGroup& g, const Scene& s) {
  std::printf("  drive: nominal F_d %s, realised %s (%s of it), %s take %s%s\n", g.attr("F_d_nominal").c_str(),
              g.attr("F_d_realised").c_str(), g.attr("realised_fraction").c_str(), s.domain.fixed_bubbles(),
              g.attr("F_d_wall").c_str(),
              g.attr("depleted") == "1" ? "  DEPLETED: below 90 % of the nominal" : "");
}, {{"F_d_realised", "F_d_realised"}, {"F_d_wall", "F_d_wall"}, {"depleted", "depleted"}}};

extern const StoredForm kObstacleForm{"/obstacle", [](const StoredGroup& g, const Scene&) {
  std::printf("  obstacle: drag %s, lift %s %s (time means), %s of the drive applied\n", g.attr("drag").c_str(),
              g.attr("lift").c_str(), g.attr("unit").c_str(), g.attr("drag_share").c_str());
}, {{"obstacle_drag", "drag"}, {"obstacle_lift", "lift"}, {"obstacle_drag_share", "drag_share"}}};

}  // namespace foamjam
