#pragma once
// Checkpoint state, saved and loaded through one list per class: a class
// with state to keep across a restart writes `void state(StateIO& a)` that
// names each member once (a.io("name", member)); the same function saves
// and loads, so a member cannot be saved and forgotten on load. Values are
// stored exactly (doubles as doubles, integers as 64-bit), which is what
// makes "run N, checkpoint, restart, run N" bit-identical to "run 2N".
// The HDF5 implementation lives in src/io/h5_util.hpp (H5State).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace foamjam {

class StateIO {
 public:
  virtual ~StateIO() = default;
  virtual bool loading() const = 0;
  virtual void io(const std::string& name, std::vector<double>& v) = 0;
  virtual void io(const std::string& name, std::vector<std::uint64_t>& v) = 0;

  void io(const std::string& name, std::vector<std::uint32_t>& v) {
    std::vector<std::uint64_t> w(v.begin(), v.end());
    io(name, w);
    if (loading()) v.assign(w.begin(), w.end());
  }
  void io(const std::string& name, std::vector<std::int32_t>& v) {
    std::vector<std::uint64_t> w(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) w[k] = std::uint64_t(std::int64_t(v[k]));
    io(name, w);
    if (loading()) {
      v.resize(w.size());
      for (std::size_t k = 0; k < w.size(); ++k) v[k] = std::int32_t(std::int64_t(w[k]));
    }
  }
  void io(const std::string& name, double& x) {
    std::vector<double> v{x};
    io(name, v);
    if (loading()) x = v.at(0);
  }
  template <class I>
  void integer(const std::string& name, I& x) {
    std::vector<std::uint64_t> v{static_cast<std::uint64_t>(x)};
    io(name, v);
    if (loading()) x = static_cast<I>(v.at(0));
  }
  void io(const std::string& name, long& x) { integer(name, x); }
  void io(const std::string& name, int& x) { integer(name, x); }
  void io(const std::string& name, unsigned long& x) { integer(name, x); }
  void io(const std::string& name, bool& x) { integer(name, x); }
  void io(const std::string& name, std::vector<std::vector<double>>& vv) {
    std::size_t n = vv.size();
    integer(name + ".count", n);
    if (loading()) vv.assign(n, {});
    for (std::size_t k = 0; k < n; ++k) io(name + "." + std::to_string(k), vv[k]);
  }
};

}  // namespace foamjam
