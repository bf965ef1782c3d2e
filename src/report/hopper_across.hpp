#pragma once
// Private to `foamjam analyze`: a hopper clogging study across trials
// (runs with /analysis/outflow), per (w/d, gravity, alpha), the gravity
// grouped by its setting forces.drive.F_d:
//  w/d   the exit's clear width (domain.exit_width less the two rows'
//        radii) over the mean diameter 2 <R>;
//  g/F0  the gravity per bubble over the repulsion's scale (F_p/F0), the
//        group's mean (F_p = F_d F0 Ly / N differs with the box);
//  the clog probability per trial (a first clog by the outflow's
//        criterion) with its binomial standard error, and the share of
//        those clogs the flow broke within the run (with stop off: the
//        criterion's check); the persistent clog probability: trials
//        clogged at the end of their window, the jam detector's
//        persistent criterion (a clog that broke is a slip);
//  the first clog's arch size and bubbles left, mean and standard error;
//  the survival function of the number flowed out before the first clog,
//        S(n) = P(more than n flowed), Kaplan-Meier with the trials that
//        drained or ran out of time censored at their exits; its median.
#include <map>
#include <string>
#include <tuple>
#include <vector>

namespace foamjam {

struct Scene;

namespace report_detail {

class HopperAcross {
 public:
  void collect(const std::string& path, const std::string& prefix, const Scene& s);
  void print() const;

  struct Trial {
    bool clogged = false, resumed = false, drained = false;
    bool lasting = false;  // clogged at the window's end: a clog by the jam detector's persistent criterion
    double flowed = 0;  // exits before the first clog, or all of them (censored)
    double arch = 0, left = 0, n_start = 0;
    double g_F0 = 0;
  };
  // Kaplan-Meier S(n) at each distinct clog count: (n, S after it).
  static std::vector<std::pair<double, double>> survival(const std::vector<Trial>& t);

 private:
  std::map<std::tuple<double, double, double>, std::vector<Trial>> groups_;  // (w/d, F_d, alpha)
};

}  // namespace report_detail
}  // namespace foamjam
