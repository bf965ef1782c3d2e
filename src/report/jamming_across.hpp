#pragma once
// Private to `foamjam analyze`: the jamming points of many packings (the
// compress jobs' /analysis/compression with protocol bisect) and the
// scaling laws above them, per family of packings (radii, attraction,
// repulsion law) and size N:
//  phi_c: mean, sample standard deviation (the width of its distribution)
//    and standard error over the packings; the width against N as a power
//    law, sd ~ N^-Omega, by least squares in log-log weighted by the
//    relative error of each sd, 1/sqrt(2 (n - 1));
//  Z_c of the non-rattlers at phi_c and how many packings were isostatic;
//  beta (p ~ (phi - phi_c)^beta) and gamma (Z - 4 ~ (phi - phi_c)^gamma,
//    Z of the non-rattlers, Z_c = 4 in 2D for N -> infinity), fitted per
//    packing over its states above phi_c with p > 100 p_threshold (where
//    the threshold's own offset of phi_c is below 1 % of phi - phi_c for
//    the harmonic and hertz laws) and still jammed, then the mean and its
//    standard error over the packings; the same for the exponent of the
//    shear modulus, G ~ (phi - phi_c)^x, where G was measured.
#include <map>
#include <string>
#include <vector>

namespace foamjam {

struct Scene;

namespace report_detail {

class JammingAcross {
 public:
  // One file's root (prefix "") or a sweep job's group.
  void collect(const std::string& path, const std::string& prefix, const Scene& s);
  void print() const;

 private:
  struct Packing {
    double phi_c = 0, Z_c = 0, beta = 0, gamma = 0, shear = 0;  // shear: the exponent of G
    long excess = 0;
    bool beta_ok = false, gamma_ok = false, shear_ok = false;
    long unjammed_above = 0;  // states above phi_c that rearranged into an unjammed one
  };
  // family (radii, alpha, law) -> N -> packings
  std::map<std::string, std::map<long, std::vector<Packing>>> families_;
};

}  // namespace report_detail
}  // namespace foamjam
