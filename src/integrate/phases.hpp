#pragma once
// Time per phase of a run (tree, density, gradients, forces, gravity, kick/drift, ...): wall time
// and the process CPU time (all threads); on a shared machine the CPU time is the robust measure
// of a phase's cost. A phase is timed by a scope: `auto t = phases_.scope("tree");`.
#include <time.h>

#include <chrono>
#include <map>
#include <string>

namespace isph::integrate {

class Phases {
 public:
  class Scope {
   public:
    Scope(Phases& p, const char* name) : p_(p), name_(name), c0_(cpu_now()) {}
    ~Scope() {
      p_.wall_[name_] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      p_.cpu_[name_] += cpu_now() - c0_;
    }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    Phases& p_;
    const char* name_;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    double c0_;
  };
  [[nodiscard]] Scope scope(const char* name) { return Scope(*this, name); }
  const std::map<std::string, double>& wall() const { return wall_; }
  const std::map<std::string, double>& cpu() const { return cpu_; }

  static double cpu_now() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
  }

 private:
  std::map<std::string, double> wall_, cpu_;
};

}  // namespace isph::integrate
