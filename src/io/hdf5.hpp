#pragma once
// A small RAII layer over the HDF5 C API (serial). Every failure becomes an isph::InputError that
// names the file and the object (group/dataset/attribute path); HDF5's own error-stack printing
// is switched off. Strings are written only as fixed-length attributes (yt 4.1.4 cannot read
// variable-length string attributes).
#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace isph::h5 {

// HDF5 native memory type of T (double, float, [u]int8/32/64).
template <class T> hid_t native_type();

// Owns one HDF5 identifier; closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  hid_t release() { hid_t id = id_; id_ = H5I_INVALID_HID; return id; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Shape and on-disk class of a dataset.
struct DatasetInfo {
  std::vector<hsize_t> dims;
  H5T_class_t type_class = H5T_NO_CLASS;
  std::size_t type_size = 0;
};

// A group (the root group of a file included). Object paths in messages are absolute.
class Group {
 public:
  Group() = default;
  Group(Handle h, std::string file, std::string path)
      : h_(std::move(h)), file_(std::move(file)), path_(std::move(path)) {}
  hid_t id() const { return h_.get(); }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string child_path(const std::string& name) const;
  [[noreturn]] void fail(const std::string& name, const std::string& reason) const;

  bool has(const std::string& name) const;       // a link (group or dataset) of that name
  bool has_attr(const std::string& name) const;
  Group open_group(const std::string& name) const;    // throws InputError when missing
  Group create_group(const std::string& name) const;
  // Any child object (group or dataset) as a Group-typed handle, for its attributes.
  Group open_object(const std::string& name) const;

  // ---- attributes ----
  template <class T> void write_attr(const std::string& name, T value) const {
    write_attr_raw(name, native_type<T>(), &value, 0);
  }
  template <class T> void write_attr_array(const std::string& name, std::span<const T> v) const {
    write_attr_raw(name, native_type<T>(), v.data(), v.size());
  }
  void write_attr_string(const std::string& name, const std::string& s) const;  // fixed length

  // Reads all elements (converted to T); a scalar reads as one element.
  template <class T> std::vector<T> read_attr_array(const std::string& name) const {
    std::vector<T> out(attr_size(name));
    read_attr_raw(name, native_type<T>(), out.data());
    return out;
  }
  template <class T> T read_attr(const std::string& name) const {
    if (attr_size(name) != 1) fail("attribute " + name, "expected a scalar");
    T v{};
    read_attr_raw(name, native_type<T>(), &v);
    return v;
  }
  std::string read_attr_string(const std::string& name) const;

  // ---- datasets: 1-D (ncomp == 1) or N x ncomp, row-major ----
  template <class T>
  void write_dataset(const std::string& name, std::span<const T> data, std::size_t ncomp = 1) const {
    write_dataset_raw(name, native_type<T>(), data.data(), data.size() / ncomp, ncomp);
  }
  DatasetInfo dataset_info(const std::string& name) const;  // throws when missing
  // Reads the whole dataset converted to T, checking its shape is (n) (ncomp == 1) or
  // (n, ncomp); n = SIZE_MAX accepts any length.
  template <class T>
  std::vector<T> read_dataset(const std::string& name, std::size_t n, std::size_t ncomp = 1) const {
    std::vector<T> out;
    out.resize(check_shape(name, n, ncomp) * ncomp);
    read_dataset_raw(name, native_type<T>(), out.data());
    return out;
  }
  std::size_t check_shape(const std::string& name, std::size_t n, std::size_t ncomp) const;

 private:
  void write_attr_raw(const std::string& name, hid_t type, const void* data, std::size_t n) const;
  std::size_t attr_size(const std::string& name) const;
  void read_attr_raw(const std::string& name, hid_t type, void* out) const;
  void write_dataset_raw(const std::string& name, hid_t type, const void* data, std::size_t n,
                         std::size_t ncomp) const;
  void read_dataset_raw(const std::string& name, hid_t type, void* out) const;

  Handle h_;
  std::string file_, path_;
};

// An open file; root() gives its "/" group.
class File {
 public:
  File() = default;
  File(File&&) = default;
  File& operator=(File&&) = default;
  static File create(const std::string& path);     // truncates
  static File open_read(const std::string& path);  // missing / not HDF5 / truncated: InputError
  Group& root() { return root_; }
  const Group& root() const { return root_; }
  void flush();
  void close();  // flushes and closes; errors (e.g. disk full) throw
  ~File();

 private:
  Handle h_;
  Group root_;
  std::string path_;
};

// Switches off HDF5's automatic error printing (idempotent).
void silence_errors();

}  // namespace isph::h5
