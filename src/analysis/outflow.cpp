// A hopper's outflow (/analysis/outflow): every exit, the flow rate, the
// clog and the clogging arch.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {

std::vector<std::uint32_t> find_arch(const System& sys, double x0, double x1, double band) {
  const auto& p = sys.p;
  const std::size_t n = p.size(), nm = p.n_mobile;
  const double mid = sys.domain.mid_y();
  // Memory index -> window node (mobile, box x in [x0, x1]); nodes in id order.
  std::vector<long> node(n, -1);
  std::vector<std::size_t> at;  // node -> memory index
  for (std::size_t i = 0; i < nm; ++i) {
    const double x = sys.domain.wrap_x(p.x[i]);
    if (x >= x0 && x <= x1) at.push_back(i);
  }
  std::sort(at.begin(), at.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  for (std::size_t k = 0; k < at.size(); ++k) node[at[k]] = long(k);
  std::vector<std::vector<std::size_t>> adj(at.size());
  std::vector<char> bottom(at.size(), 0), top(at.size(), 0);
  sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
    if (!(delta > -band) || (band == 0 && !(delta > 0))) return;
    const long a = node[i], b = node[j];
    if (a >= 0 && b >= 0) {
      adj[std::size_t(a)].push_back(std::size_t(b));
      adj[std::size_t(b)].push_back(std::size_t(a));
    }
    // A window bubble touching a fixed one: a wall's row below or above mid-height.
    for (const auto& [m, f] : {std::pair<long, std::uint32_t>{a, j}, std::pair<long, std::uint32_t>{b, i}})
      if (m >= 0 && p.is_fixed(f)) (p.y[f] < mid ? bottom : top)[std::size_t(m)] = 1;
  });
  for (auto& v : adj) std::sort(v.begin(), v.end());
  std::vector<long> parent(at.size(), -2);  // -2: not reached; -1: a source
  std::deque<std::size_t> q;
  for (std::size_t k = 0; k < at.size(); ++k)
    if (bottom[k]) { parent[k] = -1; q.push_back(k); }
  long end = -1;
  while (!q.empty() && end < 0) {
    const std::size_t k = q.front();
    q.pop_front();
    if (top[k]) { end = long(k); break; }
    for (std::size_t m : adj[k])
      if (parent[m] == -2) { parent[m] = long(k); q.push_back(m); }
  }
  std::vector<std::uint32_t> ids;
  for (long k = end; k >= 0; k = parent[std::size_t(k)]) ids.push_back(p.id[at[std::size_t(k)]]);
  std::reverse(ids.begin(), ids.end());
  return ids;
}

namespace {

using namespace analysis_detail;

// The exits are the outlet's (System::apply_outlet, Domain::outlet): read
// at its checks from the measured window's start on. The bubbles left are
// the mobile ones upstream of the exit's end. A clog: no exit for
// clog_time (since the last one or the window's start) while bubbles are
// left; its arch is found at the clog, in the window from one exit width
// upstream of the exit's straight part to the outlet line. A hopper that a
// sink has emptied (no bubble left) is drained, not clogged.
class OutflowAnalysis final : public Analysis {
 public:
  OutflowAnalysis(const OutflowSpec& s, const AnalysisContext& c) : s_(s), every_(std::max(1L, c.outlet_every)) {}
  std::string name() const override { return "outflow"; }
  long next_sample(long step) const override { return next_multiple(step, every_); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % every_) return;
    const Domain& d = sys.domain;
    const Constriction& h = d.constriction;
    const OutletLog& g = sys.outlet_log();
    long left = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) left += d.wrap_x(sys.p.x[i]) < h.xb;
    if (!begun_) {
      begun_ = true;
      t0_ = t_last_ = t_end_ = t;
      seen_ = g.time.size();
      n_start_ = n_left_ = left;
      return;
    }
    const bool exited = g.time.size() > seen_;
    for (; seen_ < g.time.size(); ++seen_) {
      time_.push_back(g.time[seen_]);
      id_.push_back(g.id[seen_]);
      radius_.push_back(g.radius[seen_]);
    }
    t_end_ = t;
    if (exited) {
      t_last_ = time_.back();
      // A flow that resumes (with stop off) ends the clog: its arch broke.
      if (clogged_) clog_end_.back() = time_[std::size_t(clog_exits_.back())];  // the first exit after it
      clogged_ = false;
      arch_.clear();
    }
    if (!clogged_) n_left_ = left;
    queued_ = long(g.queue_id.size());
    drained_ = left == 0;
    if (!clogged_ && !drained_ && t - t_last_ >= s_.clog_time) {
      clogged_ = true;
      const double w = d.Ly - 2 * h.depth;
      const auto arch = find_arch(sys, h.xa + h.taper - w, d.outlet.line, s_.contact == "band" ? sys.ff.params().attraction.eps : 0.0);
      arch_.assign(arch.begin(), arch.end());
      clog_start_.push_back(t_last_);
      clog_end_.push_back(-1.0);
      clog_exits_.push_back(double(time_.size()));
      clog_left_.push_back(double(left));
      clog_arch_.push_back(double(arch.size()));
    }
  }
  bool stop_requested() const override { return s_.stop && (clogged_ || drained_); }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "exit_time", time_, {n}, "tau");
    w.write_analysis(name(), "exit_id", id_, {n}, "1");
    w.write_analysis(name(), "exit_radius", radius_, {n}, "<R>");
    w.write_analysis(name(), "arch_id", arch_, {arch_.size()}, "1");
    // Every clog of the window (more than one only with stop off): when
    // the flow stopped (the last exit before it, or the window's start),
    // when it resumed (the next exit; -1: it lasted to the end), the exits
    // before it, the bubbles left and the arch's size.
    const std::size_t nc = clog_start_.size();
    w.write_analysis(name(), "clog_start", clog_start_, {nc}, "tau");
    w.write_analysis(name(), "clog_end", clog_end_, {nc}, "tau");
    w.write_analysis(name(), "clog_exits", clog_exits_, {nc}, "1");
    w.write_analysis(name(), "clog_left", clog_left_, {nc}, "1");
    w.write_analysis(name(), "clog_arch", clog_arch_, {nc}, "1");
    w.set_analysis_attr(name(), "t_end", t_end_);
    const double span = (clogged_ ? t_last_ : t_end_) - t0_;
    w.set_analysis_attr(name(), "exits", double(n));
    w.set_analysis_attr(name(), "flow_rate", span > 0 ? double(n) / span : kNaN);
    w.set_analysis_attr(name(), "clogged", clogged_ ? 1.0 : 0.0);
    w.set_analysis_attr(name(), "t_clog", clogged_ ? t_last_ : -1.0);
    w.set_analysis_attr(name(), "arch_size", double(arch_.size()));
    w.set_analysis_attr(name(), "drained", drained_ ? 1.0 : 0.0);
    w.set_analysis_attr(name(), "n_start", double(n_start_));
    w.set_analysis_attr(name(), "n_left", double(n_left_));
    w.set_analysis_attr(name(), "queued", double(queued_));
    w.set_analysis_attr(name(), "parameters",
                        "{\"clog_time\": " + fmt_num(s_.clog_time, 17) + ", \"stop\": " + (s_.stop ? "true" : "false") +
                            ", \"contact\": \"" + s_.contact + "\"}");
  }
  void state(StateIO& a) override {
    std::vector<double> scal = {t0_, t_last_, t_end_, clogged_ ? 1.0 : 0.0, drained_ ? 1.0 : 0.0, begun_ ? 1.0 : 0.0,
                                double(seen_), double(n_start_), double(n_left_), double(queued_)};
    a.io("scalars", scal);
    a.io("time", time_); a.io("id", id_); a.io("radius", radius_); a.io("arch", arch_);
    a.io("clog_start", clog_start_); a.io("clog_end", clog_end_); a.io("clog_exits", clog_exits_);
    a.io("clog_left", clog_left_); a.io("clog_arch", clog_arch_);
    if (a.loading()) {
      t0_ = scal.at(0); t_last_ = scal.at(1); t_end_ = scal.at(2); clogged_ = scal.at(3) != 0; drained_ = scal.at(4) != 0;
      begun_ = scal.at(5) != 0; seen_ = std::size_t(scal.at(6)); n_start_ = long(scal.at(7)); n_left_ = long(scal.at(8)); queued_ = long(scal.at(9));
    }
  }

 private:
  OutflowSpec s_;
  long every_;
  bool begun_ = false, clogged_ = false, drained_ = false;
  double t0_ = 0, t_last_ = 0, t_end_ = 0;
  std::size_t seen_ = 0;  // the outlet's exits read so far
  long n_start_ = 0;      // bubbles upstream of the exit's end at the window's start
  long n_left_ = 0;       // ... at the clog, else at the last check
  long queued_ = 0;       // a reinsert outlet's bubbles waiting for a spot at the last check
  std::vector<double> time_, id_, radius_, arch_;
  std::vector<double> clog_start_, clog_end_, clog_exits_, clog_left_, clog_arch_;  // every clog
};

}  // namespace

std::unique_ptr<Analysis> make_outflow(const OutflowSpec& s, const AnalysisContext& c) {
  return std::make_unique<OutflowAnalysis>(s, c);
}

extern const StoredForm kOutflowForm{"/analysis/outflow", [](const StoredGroup& g, const Scene&) {
  const bool c = g.attr("clogged") == "1", dr = g.attr("drained") == "1";
  std::printf("    %s exits, flow rate %s per tau; %s\n", g.attr("exits").c_str(), g.attr("flow_rate").c_str(),
              c ? ("clogged after t = " + g.attr("t_clog") + " with " + g.attr("n_left") + " bubbles left, arch of " + g.attr("arch_size") + " bubbles").c_str()
                : dr ? "drained: no bubble left in the hopper" : "no clog");
}, {{"clogged", "clogged"}, {"drained", "drained"}, {"outflow", "exits"}, {"flow_rate", "flow_rate"}, {"arch_size", "arch_size"},
    {"n_left", "n_left"}}};

}  // namespace foamjam
