// Contacts broken and formed between samples, and contact-network snapshots.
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

// Contacts (overlapping pairs) by id, compared between consecutive
// samples: broken = in the previous set and not in this one, formed = the
// reverse. Each sample sorts the contact keys, O(C log C) per sample.
class ContactChanges final : public Analysis {
 public:
  ContactChanges(const ContactChangesSpec& s, const AnalysisContext&) : s_(s) {}
  std::string name() const override { return "contact_changes"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    cur_.clear();
    const auto& p = sys.p;
    // The threshold (0, or -eps for the band) and the hysteresis h: a pair
    // that was a contact at the previous sample stays one while delta >=
    // threshold - h, a pair that was not becomes one when delta >
    // threshold + h. Without either, a contact is delta > 0, as before.
    const bool band = s_.contact == "band";
    const double thr = band ? -sys.ff.params().attraction.eps : 0.0, h = s_.hysteresis;
    const bool plain = !band && h == 0;
    sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
      const std::uint64_t a = p.id[i], b = p.id[j];
      const std::uint64_t key = a < b ? (a << 32 | b) : (b << 32 | a);
      bool on;
      if (plain) {
        on = delta > 0;
      } else {
        const bool was = have_prev_ && std::binary_search(prev_.begin(), prev_.end(), key);
        on = was ? delta >= thr - h : delta > thr + h;
      }
      if (on) cur_.push_back(key);
    });
    std::sort(cur_.begin(), cur_.end());
    if (have_prev_) {
      const EdgeChanges c = compare_edges(prev_, cur_);
      time_.push_back(t);
      broken_.push_back(double(c.lost));
      formed_.push_back(double(c.formed));
      contacts_.push_back(double(cur_.size()));
    }
    prev_.swap(cur_);
    have_prev_ = true;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "time", time_, {n}, "tau");
    w.write_analysis(name(), "broken", broken_, {n}, "contacts per comparison");
    w.write_analysis(name(), "formed", formed_, {n}, "contacts per comparison");
    w.write_analysis(name(), "contacts", contacts_, {n}, "contacts");
    double mb, sb, mf, sf;
    mean_std(broken_, mb, sb);
    mean_std(formed_, mf, sf);
    w.set_analysis_attr(name(), "mean_broken", n ? mb : 0.0);
    w.set_analysis_attr(name(), "std_broken", n > 1 ? sb : 0.0);
    w.set_analysis_attr(name(), "mean_formed", n ? mf : 0.0);
    write_count_histogram(w, name(), broken_, "broken contacts per comparison");
    std::ostringstream par;
    par << "{\"every\": " << s_.every << ", \"contact\": \"" << s_.contact << "\", \"hysteresis\": " << s_.hysteresis << "}";
    w.set_analysis_attr(name(), "parameters", par.str());
  }

 private:
  ContactChangesSpec s_;
  std::vector<std::uint64_t> prev_, cur_;
  bool have_prev_ = false;
  std::vector<double> time_, broken_, formed_, contacts_;

 public:
  void state(StateIO& a) override {
    a.io("prev", prev_); a.io("have_prev", have_prev_);  // cur_ is per-sample scratch
    a.io("time", time_); a.io("broken", broken_); a.io("formed", formed_); a.io("contacts", contacts_);
  }
};

// Contact-network snapshots: pairs with delta > min_overlap (R_i + R_j), by
// id, with their overlaps and the segment between the centres (minimum
// image, so a segment may stick out of the box across x = 0 or Lx).
class ContactNetwork final : public Analysis {
 public:
  ContactNetwork(const ContactNetworkSpec& s, const AnalysisContext& c) : s_(s), c_(c) {
    if (s_.times.empty()) s_.times.push_back(c_.t_end);
  }
  std::string name() const override { return "contact_network"; }
  // Two steps early, so that rounding in t = step dt cannot skip one.
  long next_sample(long step) const override {
    if (next_ >= s_.times.size()) return std::numeric_limits<long>::max();
    return std::max(step, long(std::floor((s_.times[next_] - 1e-9) / c_.dt)) - 2);
  }
  void sample(long, double t, const System& sys, const Energies*) override {
    while (next_ < s_.times.size() && t + 1e-9 >= s_.times[next_]) {
      snap(t, sys);
      ++next_;
    }
  }
  void finish(long, double t, const System& sys) override {
    // A run that ended early (jammed) still gets its remaining snapshots.
    if (next_ < s_.times.size()) { snap(t, sys); next_ = s_.times.size(); }
  }
  void write(H5mdWriter& w) const override {
    const std::size_t np = i_.size(), ns = time_.size();
    w.write_analysis(name(), "time", time_, {ns}, "tau");
    w.write_analysis(name(), "offset", offset_, {offset_.size()}, "index of each snapshot's first pair (last: total)");
    w.write_analysis(name(), "i", i_, {np}, "bubble id");
    w.write_analysis(name(), "j", j_, {np}, "bubble id");
    w.write_analysis(name(), "delta", delta_, {np}, "<R>");
    w.write_analysis(name(), "relative_delta", rel_, {np}, "1 (delta / (R_i + R_j))");
    w.write_analysis(name(), "segment", seg_, {np, 4}, "<R> (x_i, y_i, x_j, y_j)");
    std::ostringstream p;
    p << "{\"times\": " << list(s_.times) << ", \"min_overlap\": " << s_.min_overlap << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }

 private:
  void snap(double t, const System& sys) {
    const auto& p = sys.p;
    if (offset_.empty()) offset_.push_back(0);
    time_.push_back(t);
    struct Row { std::uint32_t a, b; double d, r, s[4]; };
    std::vector<Row> rows;
    sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double dx, double dy, double, double delta, double Rs) {
      if (!(delta > s_.min_overlap * Rs)) return;
      // The lower id first, at its position in the box; the other end by
      // the minimum image from it.
      const bool flip = p.id[i] > p.id[j];
      const std::uint32_t a = flip ? j : i;
      const double sx = flip ? -dx : dx, sy = flip ? -dy : dy;
      // Under Lees-Edwards boundaries the end's copy in the box (x and y).
      const double xa = sys.domain.box_x(p.x[a], p.y[a]);
      const double ya = sys.domain.lees_edwards ? sys.domain.wrap_y(p.y[a]) : p.y[a];
      rows.push_back(Row{p.id[a], p.id[flip ? i : j], delta, delta / Rs, {xa, ya, xa - sx, ya - sy}});
    });
    // Ordered by id pair: the file does not depend on memory order.
    std::sort(rows.begin(), rows.end(), [](const Row& u, const Row& v) { return u.a != v.a ? u.a < v.a : u.b < v.b; });
    for (const Row& r : rows) {
      i_.push_back(r.a); j_.push_back(r.b); delta_.push_back(r.d); rel_.push_back(r.r);
      for (double v : r.s) seg_.push_back(v);
    }
    offset_.push_back(double(i_.size()));
  }
  ContactNetworkSpec s_;
  AnalysisContext c_;
  std::size_t next_ = 0;
  std::vector<double> time_, offset_, i_, j_, delta_, rel_, seg_;

 public:
  void state(StateIO& a) override {
    a.io("next", next_); a.io("time", time_); a.io("offset", offset_); a.io("i", i_); a.io("j", j_);
    a.io("delta", delta_); a.io("rel", rel_); a.io("seg", seg_);
  }
};

}  // namespace

std::unique_ptr<Analysis> make_contact_changes(const ContactChangesSpec& s, const AnalysisContext& c) {
  return std::make_unique<ContactChanges>(s, c);
}
std::unique_ptr<Analysis> make_contact_network(const ContactNetworkSpec& s, const AnalysisContext& c) {
  return std::make_unique<ContactNetwork>(s, c);
}

extern const StoredForm kContactChangesForm{"/analysis/contact_changes", [](const StoredGroup& g, const Scene&) {
  std::printf("    broken per comparison: mean %s, std %s; formed: mean %s\n", g.attr("mean_broken").c_str(),
              g.attr("std_broken").c_str(), g.attr("mean_formed").c_str());
}, {{"contacts_broken", "mean_broken"}}};

extern const StoredForm kContactNetworkForm{"/analysis/contact_network", [](const StoredGroup& g, const Scene&) {
  const auto t = g.doubles("time");
  const auto off = g.doubles("offset");
  for (std::size_t k = 0; k < t.size(); ++k)
    std::printf("    t = %-8g %g pairs above the overlap threshold\n", t[k], off[k + 1] - off[k]);
}, {}};

}  // namespace foamjam
