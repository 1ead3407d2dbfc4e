#include "core/particles.hpp"

#include <stdexcept>

namespace isph {

const char* part_type_name(int type) {
  switch (type) {
    case 0: return "gas";
    case 1: return "dark matter";
    case 2: return "boundary";
    case 4: return "star";
    default: return "unused";
  }
}

void GasFields::resize(std::size_t n) {
  for (auto* v : {&h, &rho, &omega, &entropy, &entropy_pred, &vpx, &vpy, &vpz, &dentropy_dt, &pressure, &sound_speed, &alpha,
                  &div_v, &div_v_old, &curl_x, &curl_y, &curl_z, &balsara, &v_sig, &alpha_loc,
                  &du_dt_cond})
    v->resize(n, 0.0);
  for (auto& v : c) v.resize(n, 0.0);
  isph_fallback.resize(n, 0);
}

void GasFields::resize_analysis(std::size_t n) {
  for (auto* v : {&h, &rho, &entropy, &alpha}) v->resize(n, 0.0);
}

namespace {
void grow(std::vector<double>& v, std::size_t n) {
  if (v.size() < n) v.resize(n, 0.0);
}
}  // namespace

void GasFields::ensure_density_fields() {
  const std::size_t n = h.size();
  for (auto* v : {&omega, &pressure, &sound_speed}) grow(*v, n);
  if (entropy_pred.size() < n) entropy_pred = entropy;
}

void GasFields::ensure_gradient_fields() {
  const std::size_t n = h.size();
  for (auto* v : {&vpx, &vpy, &vpz, &div_v, &curl_x, &curl_y, &curl_z, &balsara, &alpha_loc}) grow(*v, n);
  for (auto& v : c) grow(v, n);
  if (isph_fallback.size() < n) isph_fallback.resize(n, 0);
}

std::size_t Particles::offset(int type) const {
  std::size_t o = 0;
  for (int t = 0; t < type; ++t) o += count[t];
  return o;
}

void Particles::resize(const std::array<std::size_t, kNumTypes>& counts, Storage storage) {
  count = counts;
  std::size_t n = 0;
  for (auto c : counts) n += c;
  if (storage == Storage::Analysis) {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &mass, &potential}) v->resize(n, 0.0);
    id.resize(n, 0);
    gas.resize_analysis(counts[0]);
    return;
  }
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az, &mass, &softening, &potential})
    v->resize(n, 0.0);
  id.resize(n, 0);
  time_bin.resize(n, 0);
  ti_begin.resize(n, 0);
  ti_end.resize(n, 0);
  gas.resize(counts[0]);
}

namespace {
template <class T>
void permute_range(std::vector<T>& v, std::size_t first, std::span<const uint32_t> perm,
                   std::vector<T>& tmp) {
  if (v.empty()) return;  // not allocated (Storage::Analysis)
  tmp.resize(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k) tmp[k] = v[first + perm[k]];
  for (std::size_t k = 0; k < perm.size(); ++k) v[first + k] = tmp[k];
}
}  // namespace

void Particles::permute(std::size_t first, std::span<const uint32_t> perm) {
  std::vector<double> td;
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az, &mass, &softening, &potential})
    permute_range(*v, first, perm, td);
  std::vector<uint64_t> tu;
  permute_range(id, first, perm, tu);
  std::vector<int8_t> tb;
  permute_range(time_bin, first, perm, tb);
  std::vector<int64_t> ti;
  permute_range(ti_begin, first, perm, ti);
  permute_range(ti_end, first, perm, ti);
  if (first < n_gas()) {
    if (first + perm.size() > n_gas())
      throw std::logic_error("Particles::permute: permutation crosses the gas range");
    for (auto* v : {&gas.h, &gas.rho, &gas.omega, &gas.entropy, &gas.entropy_pred, &gas.vpx,
                    &gas.vpy, &gas.vpz, &gas.dentropy_dt, &gas.pressure,
                    &gas.sound_speed, &gas.alpha, &gas.div_v, &gas.div_v_old, &gas.curl_x,
                    &gas.curl_y, &gas.curl_z, &gas.balsara, &gas.v_sig, &gas.alpha_loc,
                    &gas.du_dt_cond})
      permute_range(*v, first, perm, td);
    for (auto& v : gas.c) permute_range(v, first, perm, td);
    std::vector<uint8_t> t8;
    permute_range(gas.isph_fallback, first, perm, t8);
  }
}

}  // namespace isph
