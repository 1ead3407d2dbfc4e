#include "analysis/outputs.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>

#include "core/error.hpp"
#include "io/hdf5.hpp"

namespace isph::analysis {

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string tmp_name(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

void commit(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(path + ": cannot write (rename failed)");
  }
}

}  // namespace

void Provenance::add(const std::string& key, const std::string& value) { items.emplace_back(key, value); }

void Provenance::add(const std::string& key, double value, const std::string& unit) {
  add(key, unit.empty() ? num(value) : num(value) + " " + unit);
}

void Provenance::add(const std::string& key, double x, double y, double z, const std::string& unit) {
  add(key, unit.empty() ? format_vec(x, y, z) : format_vec(x, y, z) + " " + unit);
}

std::string format_vec(double x, double y, double z) { return num(x) + ", " + num(y) + ", " + num(z); }

void write_csv(const std::string& path, const Provenance& prov, const std::vector<CsvColumn>& cols) {
  if (cols.empty()) throw Error(path + ": no columns to write");
  const std::size_t n = cols[0].values.size();
  for (const auto& c : cols) {
    if (c.name.empty() || c.name.find(',') != std::string::npos || c.unit.find(',') != std::string::npos)
      throw Error(path + ": bad column name '" + c.name + "'");
    if (c.values.size() != n) throw Error(path + ": column " + c.name + " has a different length");
  }
  const std::string tmp = tmp_name(path);
  {
    std::ofstream f(tmp);
    if (!f) throw Error(path + ": cannot open for writing");
    f << "# " << prov.command << "\n";
    for (const auto& [k, v] : prov.items) f << "# " << k << " = " << v << "\n";
    for (std::size_t c = 0; c < cols.size(); ++c)
      f << (c ? "," : "") << cols[c].name << " [" << (cols[c].unit.empty() ? "-" : cols[c].unit) << "]";
    f << "\n";
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t c = 0; c < cols.size(); ++c) f << (c ? "," : "") << num(cols[c].values[i]);
      f << "\n";
    }
    f.flush();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw Error(path + ": write failed");
    }
  }
  commit(tmp, path);
}

void write_hdf5_atomic(const std::string& path, const std::function<void(const h5::Group& root)>& fill) {
  const std::string tmp = tmp_name(path);
  try {
    auto f = h5::File::create(tmp);
    fill(f.root());
    f.close();
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  commit(tmp, path);
}

void write_particle_hdf5(const std::string& path, const Provenance& prov,
                         const std::vector<uint64_t>& ids, const std::vector<H5Field>& fields) {
  write_hdf5_atomic(path, [&](const h5::Group& root) {
    root.write_attr_string("isph_command", prov.command);
    for (const auto& [k, v] : prov.items) root.write_attr_string(k, v);
    root.write_dataset<uint64_t>("ParticleIDs", std::span<const uint64_t>(ids));
    for (const auto& fl : fields) {
      const std::size_t len = fl.ivalues.empty() ? fl.values.size() : fl.ivalues.size();
      if (len != ids.size() * fl.ncomp) throw Error(path + ": field " + fl.name + " has the wrong length");
      if (fl.ivalues.empty())
        root.write_dataset<double>(fl.name, std::span<const double>(fl.values), fl.ncomp);
      else
        root.write_dataset<int32_t>(fl.name, std::span<const int32_t>(fl.ivalues), fl.ncomp);
      root.open_object(fl.name).write_attr_string("units", fl.unit.empty() ? "-" : fl.unit);
    }
  });
}

}  // namespace isph::analysis
