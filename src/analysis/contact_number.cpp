// The contact number: Z of every mobile bubble and Z of the non-rattlers
// (analysis.contact_number; docs/analysis.md). A contact is a listed pair
// with delta > min_overlap (R_i + R_j), so the overlaps a minimiser leaves
// (of the order of its tolerance) are not counted. A rattler has fewer
// than d + 1 = 3 contacts; removing one can make a neighbour a rattler, so
// they are removed until none is left (O'Hern et al., PRE 68, 011306).
// Contacts with fixed bubbles (walls, an obstacle) count for the mobile
// bubble; fixed bubbles are never rattlers and never counted in Z.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {

ContactCount count_contacts(const System& sys, double min_overlap) {
  const std::size_t nm = sys.p.n_mobile;
  std::vector<std::uint32_t> deg(nm, 0), fixed_deg(nm, 0);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> mm;  // mobile-mobile contacts
  ContactCount c;
  sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double Rs) {
    if (i >= nm && j >= nm) return;
    if (!(delta > min_overlap * Rs)) return;
    ++c.contacts;
    if (i < nm) ++deg[i];
    if (j < nm) ++deg[j];
    if (i >= nm) ++fixed_deg[j];
    if (j >= nm) ++fixed_deg[i];
    if (i < nm && j < nm) mm.emplace_back(i, j);
  });
  double zsum = 0;
  for (std::uint32_t z : deg) zsum += z;
  c.Z = nm ? zsum / double(nm) : 0.0;
  // Mobile neighbours of each mobile bubble (CSR), for the removal.
  std::vector<std::uint32_t> start(nm + 1, 0), nb(2 * mm.size());
  for (const auto& [i, j] : mm) { ++start[i + 1]; ++start[j + 1]; }
  for (std::size_t k = 0; k < nm; ++k) start[k + 1] += start[k];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (const auto& [i, j] : mm) { nb[fill[i]++] = j; nb[fill[j]++] = i; }
  std::vector<char> gone(nm, 0);
  std::vector<std::uint32_t> queue;
  for (std::uint32_t i = 0; i < nm; ++i)
    if (deg[i] < 3) { gone[i] = 1; queue.push_back(i); }
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const std::uint32_t i = queue[q];
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::uint32_t j = nb[k];
      if (gone[j]) continue;
      if (--deg[j] < 3) { gone[j] = 1; queue.push_back(j); }
    }
  }
  c.rattlers = long(queue.size());
  c.non_rattlers = long(nm) - c.rattlers;
  // deg now counts each non-rattler's contacts with non-rattlers and fixed bubbles.
  double znr = 0;
  long nr_sum = 0, nr_fixed = 0;
  for (std::size_t i = 0; i < nm; ++i) {
    if (gone[i]) continue;
    znr += deg[i];
    nr_sum += long(deg[i]);
    nr_fixed += long(fixed_deg[i]);
  }
  // A contact between two non-rattlers is in both their counts, one with a
  // fixed bubble in one.
  c.nonrattler_contacts = (nr_sum - nr_fixed) / 2 + nr_fixed;
  c.Z_nonrattler = c.non_rattlers > 0 ? znr / double(c.non_rattlers) : 0.0;
  return c;
}

namespace {

// Every `every` steps of the measured window; a run that ends before its
// first sample (a static packing's one-step run) is sampled at its end.
class ContactNumber final : public Analysis {
 public:
  explicit ContactNumber(const ContactNumberSpec& s) : s_(s) {}
  std::string name() const override { return "contact_number"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    take(t, sys);
  }
  void finish(long, double t, const System& sys) override {
    if (time_.empty()) { take(t, sys); at_end_ = 1; }
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "time", time_, {n}, "tau");
    w.write_analysis(name(), "Z", z_, {n}, "1 (contacts per mobile bubble)");
    w.write_analysis(name(), "Z_nonrattler", znr_, {n}, "1 (contacts per non-rattler)");
    w.write_analysis(name(), "rattlers", rat_, {n}, "1 (bubbles)");
    w.write_analysis(name(), "contacts", con_, {n}, "1 (pairs with delta > min_overlap (R_i + R_j))");
    auto mean = [](const std::vector<double>& v) {
      double m, sd;
      analysis_detail::mean_std(v, m, sd);
      return m;
    };
    w.set_analysis_attr(name(), "Z", mean(z_));
    w.set_analysis_attr(name(), "Z_nonrattler", mean(znr_));
    w.set_analysis_attr(name(), "rattlers", mean(rat_));
    w.set_analysis_attr(name(), "samples", double(n));
    w.set_analysis_attr(name(), "sampled_at_end", double(at_end_));
    w.set_analysis_attr(name(), "min_overlap", s_.min_overlap);
    std::ostringstream par;
    par << "{\"every\": " << s_.every << ", \"min_overlap\": " << s_.min_overlap << "}";
    w.set_analysis_attr(name(), "parameters", par.str());
  }
  void state(StateIO& a) override {
    a.io("sampled_at_end", at_end_);
    a.io("time", time_); a.io("Z", z_); a.io("Z_nonrattler", znr_); a.io("rattlers", rat_); a.io("contacts", con_);
  }

 private:
  void take(double t, const System& sys) {
    const ContactCount c = count_contacts(sys, s_.min_overlap);
    time_.push_back(t);
    z_.push_back(c.Z);
    znr_.push_back(c.Z_nonrattler);
    rat_.push_back(double(c.rattlers));
    con_.push_back(double(c.contacts));
  }
  ContactNumberSpec s_;
  std::vector<double> time_, z_, znr_, rat_, con_;
  int at_end_ = 0;
};

}  // namespace

std::unique_ptr<Analysis> make_contact_number(const ContactNumberSpec& s, const AnalysisContext&) {
  return std::make_unique<ContactNumber>(s);
}

extern const StoredForm kContactNumberForm{"/analysis/contact_number", [](const StoredGroup& g, const Scene&) {
  auto at = [&](const char* k) { return g.attr(k); };
  std::printf("    Z %s per mobile bubble; non-rattlers: Z %s, rattlers %s (%s samples%s; contact: delta > %s (R_i + R_j))\n",
              at("Z").c_str(), at("Z_nonrattler").c_str(), at("rattlers").c_str(), at("samples").c_str(),
              at("sampled_at_end") == "1" ? ", at the end" : "", at("min_overlap").c_str());
}, {{"Z", "Z"}, {"Z_nonrattler", "Z_nonrattler"}, {"rattlers", "rattlers"}}};

}  // namespace foamjam
