#include "io/hdf5.hpp"

#include <filesystem>
#include <limits>

#include "core/error.hpp"

namespace isph::h5 {

template <> hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t native_type<float>() { return H5T_NATIVE_FLOAT; }
template <> hid_t native_type<uint64_t>() { return H5T_NATIVE_UINT64; }
template <> hid_t native_type<int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t native_type<uint32_t>() { return H5T_NATIVE_UINT32; }
template <> hid_t native_type<int32_t>() { return H5T_NATIVE_INT32; }
template <> hid_t native_type<int8_t>() { return H5T_NATIVE_INT8; }
template <> hid_t native_type<uint8_t>() { return H5T_NATIVE_UINT8; }

void silence_errors() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() {
  if (id_ >= 0 && closer_) closer_(id_);
  id_ = H5I_INVALID_HID;
}

std::string Group::child_path(const std::string& name) const {
  return path_ == "/" ? "/" + name : path_ + "/" + name;
}

void Group::fail(const std::string& name, const std::string& reason) const {
  // `name` may be "attribute X" or a child name.
  const bool attr = name.rfind("attribute ", 0) == 0;
  std::string what = attr ? path_ + " " + name : child_path(name);
  if (what.size() > 1 && what[0] == '/') what.erase(0, 1);
  throw InputError(file_, what.empty() ? "/" : what, reason);
}

bool Group::has(const std::string& name) const {
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}

bool Group::has_attr(const std::string& name) const {
  return H5Aexists(id(), name.c_str()) > 0;
}

Group Group::open_group(const std::string& name) const {
  if (!has(name)) fail(name, "missing group");
  hid_t g = H5Gopen2(id(), name.c_str(), H5P_DEFAULT);
  if (g < 0) fail(name, "cannot open group (not a group, or the file is corrupt)");
  return Group(Handle(g, H5Gclose), file_, child_path(name));
}

Group Group::open_object(const std::string& name) const {
  if (!has(name)) fail(name, "missing object");
  hid_t o = H5Oopen(id(), name.c_str(), H5P_DEFAULT);
  if (o < 0) fail(name, "cannot open object");
  return Group(Handle(o, H5Oclose), file_, child_path(name));
}

Group Group::create_group(const std::string& name) const {
  hid_t g = H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) fail(name, "cannot create group");
  return Group(Handle(g, H5Gclose), file_, child_path(name));
}

void Group::write_attr_raw(const std::string& name, hid_t type, const void* data,
                           std::size_t n) const {
  hsize_t dim = n;
  Handle space(n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &dim, nullptr), H5Sclose);
  if (!space.valid()) fail("attribute " + name, "cannot create dataspace");
  if (has_attr(name)) H5Adelete(id(), name.c_str());
  Handle a(H5Acreate2(id(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid() || H5Awrite(a.get(), type, data) < 0) fail("attribute " + name, "cannot write");
}

void Group::write_attr_string(const std::string& name, const std::string& s) const {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  // Fixed-length, null-padded (as GADGET-4 writes them); HDF5 refuses size 0.
  H5Tset_size(type.get(), s.empty() ? 1 : s.size());
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (has_attr(name)) H5Adelete(id(), name.c_str());
  Handle a(H5Acreate2(id(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  const char zero = 0;
  if (!a.valid() || H5Awrite(a.get(), type.get(), s.empty() ? &zero : s.data()) < 0)
    fail("attribute " + name, "cannot write (too long for an attribute?)");
}

std::size_t Group::attr_size(const std::string& name) const {
  if (!has_attr(name)) fail("attribute " + name, "missing attribute");
  Handle a(H5Aopen(id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) fail("attribute " + name, "cannot open");
  Handle space(H5Aget_space(a.get()), H5Sclose);
  hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail("attribute " + name, "cannot read its dataspace");
  return static_cast<std::size_t>(n);
}

void Group::read_attr_raw(const std::string& name, hid_t type, void* out) const {
  Handle a(H5Aopen(id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) fail("attribute " + name, "cannot open");
  Handle ftype(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(ftype.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) fail("attribute " + name, "not numeric");
  if (H5Aread(a.get(), type, out) < 0)
    fail("attribute " + name, "cannot read (value out of range of the expected type?)");
}

std::string Group::read_attr_string(const std::string& name) const {
  if (!has_attr(name)) fail("attribute " + name, "missing attribute");
  Handle a(H5Aopen(id(), name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle ftype(H5Aget_type(a.get()), H5Tclose);
  if (!a.valid() || H5Tget_class(ftype.get()) != H5T_STRING || H5Tis_variable_str(ftype.get()) > 0)
    fail("attribute " + name, "not a fixed-length string");
  const std::size_t size = H5Tget_size(ftype.get());
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) fail("attribute " + name, "expected one string");
  std::string s(size, '\0');
  Handle mtype(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mtype.get(), size);
  H5Tset_strpad(mtype.get(), H5T_STR_NULLPAD);
  if (H5Aread(a.get(), mtype.get(), s.data()) < 0) fail("attribute " + name, "cannot read");
  const auto end = s.find('\0');
  if (end != std::string::npos) s.resize(end);
  return s;
}

void Group::write_dataset_raw(const std::string& name, hid_t type, const void* data, std::size_t n,
                              std::size_t ncomp) const {
  hsize_t dims[2] = {n, ncomp};
  Handle space(H5Screate_simple(ncomp == 1 ? 1 : 2, dims, nullptr), H5Sclose);
  Handle d(H5Dcreate2(id(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose);
  if (!d.valid()) fail(name, "cannot create dataset");
  if (n > 0 && H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail(name, "cannot write dataset");
}

DatasetInfo Group::dataset_info(const std::string& name) const {
  if (!has(name)) fail(name, "missing dataset");
  Handle d(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) fail(name, "cannot open dataset (not a dataset, or the file is corrupt)");
  Handle space(H5Dget_space(d.get()), H5Sclose);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  DatasetInfo info;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail(name, "cannot read its dataspace");
  info.dims.resize(rank);
  H5Sget_simple_extent_dims(space.get(), info.dims.data(), nullptr);
  info.type_class = H5Tget_class(type.get());
  info.type_size = H5Tget_size(type.get());
  return info;
}

std::size_t Group::check_shape(const std::string& name, std::size_t n, std::size_t ncomp) const {
  const DatasetInfo info = dataset_info(name);
  if (info.type_class != H5T_INTEGER && info.type_class != H5T_FLOAT) fail(name, "not numeric");
  auto shape = [&] {
    std::string s = "(";
    for (std::size_t k = 0; k < info.dims.size(); ++k)
      s += (k ? ", " : "") + std::to_string(info.dims[k]);
    return s + ")";
  };
  const std::string want = "(" + (n == SIZE_MAX ? std::string("N") : std::to_string(n)) +
                           (ncomp == 1 ? std::string() : ", " + std::to_string(ncomp)) + ")";
  const bool rank_ok = ncomp == 1 ? info.dims.size() == 1 : info.dims.size() == 2 && info.dims[1] == ncomp;
  if (!rank_ok || (n != SIZE_MAX && info.dims[0] != n))
    fail(name, "has shape " + shape() + ", expected " + want);
  return info.dims[0];
}

void Group::read_dataset_raw(const std::string& name, hid_t type, void* out) const {
  Handle d(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) fail(name, "cannot open dataset");
  Handle space(H5Dget_space(d.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) == 0) return;
  if (H5Dread(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    fail(name, "cannot read dataset (file truncated or corrupt, or values out of range)");
}

File File::create(const std::string& path) {
  silence_errors();
  File f;
  f.path_ = path;
  f.h_ = Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!f.h_.valid()) throw InputError(path, "", "cannot create HDF5 file");
  f.root_ = Group(Handle(H5Gopen2(f.h_.get(), "/", H5P_DEFAULT), H5Gclose), path, "/");
  return f;
}

File File::open_read(const std::string& path) {
  silence_errors();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, "", "file does not exist");
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "not a regular file");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(path, "", "not an HDF5 file (or its superblock is unreadable)");
  File f;
  f.path_ = path;
  f.h_ = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.h_.valid())
    throw InputError(path, "", "cannot open as HDF5 (file truncated or corrupt?)");
  f.root_ = Group(Handle(H5Gopen2(f.h_.get(), "/", H5P_DEFAULT), H5Gclose), path, "/");
  if (f.root_.id() < 0)
    throw InputError(path, "", "cannot open the root group (file truncated or corrupt?)");
  return f;
}

void File::flush() {
  if (h_.valid() && H5Fflush(h_.get(), H5F_SCOPE_GLOBAL) < 0)
    throw InputError(path_, "", "H5Fflush failed (disk full?)");
}

void File::close() {
  if (!h_.valid()) return;
  flush();
  root_ = Group();
  const herr_t rc = H5Fclose(h_.release());  // released either way
  if (rc < 0) throw InputError(path_, "", "H5Fclose failed (disk full?)");
}

File::~File() {
  root_ = Group();
  h_.reset();
}

}  // namespace isph::h5
