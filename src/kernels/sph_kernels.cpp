#include "kernels/sph_kernels.hpp"

#include "core/error.hpp"

namespace isph::kernels {

KernelKind kernel_from_name(const std::string& name) {
  if (name == "m4") return KernelKind::M4;
  if (name == "wendland_c2") return KernelKind::WendlandC2;
  if (name == "wendland_c4") return KernelKind::WendlandC4;
  throw Error("unknown kernel '" + name + "' (expected m4, wendland_c2 or wendland_c4)");
}

const char* kernel_name(KernelKind k) {
  switch (k) {
    case KernelKind::M4: return "m4";
    case KernelKind::WendlandC2: return "wendland_c2";
    case KernelKind::WendlandC4: return "wendland_c4";
  }
  return "?";
}

}  // namespace isph::kernels
