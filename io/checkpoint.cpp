#include "io/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "kernels/exec.h"

#if defined(FERRO_HAVE_HDF5)
#include <hdf5.h>
#endif

namespace ferro {

double CheckpointData::scalar(const std::string& key) const {
  auto it = scalars.find(key);
  if (it == scalars.end()) throw CheckpointError("checkpoint value '" + key + "' missing");
  return it->second;
}

namespace {
// FNV-1a 64 over the names and bytes of every dataset, in map order.
struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void add(const void* p, size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void add(const std::string& s) { add(s.data(), s.size() + 1); }
};

uint64_t checksum(const CheckpointData& d) {
  Fnv f;
  for (const auto& [k, v] : d.scalars) f.add("s/" + k), f.add(&v, sizeof v);
  for (const auto& [k, v] : d.strings) f.add("t/" + k), f.add(v);
  for (const auto& [k, v] : d.f32) f.add("f/" + k), f.add(v.data(), v.size() * sizeof(float));
  for (const auto& [k, v] : d.i32) f.add("i/" + k), f.add(v.data(), v.size() * sizeof(int32_t));
  for (const auto& [k, v] : d.f64) f.add("d/" + k), f.add(v.data(), v.size() * sizeof(double));
  return f.h;
}
}  // namespace

#if defined(FERRO_HAVE_HDF5)
bool checkpoints_available() { return true; }

namespace {
void write_ds(hid_t file, const std::string& name, hid_t type, const void* data, size_t n) {
  const hsize_t dims[1] = {static_cast<hsize_t>(n)};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t ds =
      H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  herr_t e = ds >= 0 ? (n ? H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : 0) : -1;
  if (ds >= 0) H5Dclose(ds);
  H5Sclose(space);
  if (ds < 0 || e < 0) throw CheckpointError("cannot write dataset " + name);
}

template <class T>
std::vector<T> read_ds(hid_t file, const std::string& name, hid_t type) {
  const hid_t ds = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (ds < 0) throw CheckpointError("missing dataset " + name);
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<T> v(n);
  const herr_t e = n ? H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) : 0;
  H5Sclose(space);
  H5Dclose(ds);
  if (e < 0) throw CheckpointError("cannot read dataset " + name);
  return v;
}

// Names of the datasets in a group.
std::vector<std::string> names_in(hid_t file, const char* group) {
  std::vector<std::string> out;
  const hid_t g = H5Gopen2(file, group, H5P_DEFAULT);
  if (g < 0) return out;
  hsize_t n = 0;
  H5Gget_num_objs(g, &n);
  for (hsize_t i = 0; i < n; ++i) {
    char buf[512];
    const ssize_t len = H5Gget_objname_by_idx(g, i, buf, sizeof buf);
    if (len > 0) out.emplace_back(buf, static_cast<size_t>(len));
  }
  H5Gclose(g);
  return out;
}
}  // namespace

// fsync a file or a directory by path (POSIX): the rename below is atomic, but without these a
// crash of the machine (not of ferro) can leave the new name pointing at unwritten blocks, or
// the rename itself unrecorded.
static void fsync_path(const std::string& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw CheckpointError(p + ": cannot open to sync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw CheckpointError(p + ": cannot sync: " + std::strerror(err));
}

// Writes all of `bytes` to fd; false (errno set) on failure.
static bool write_all(int fd, const char* bytes, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, bytes, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes += w;
    n -= size_t(w);
  }
  return true;
}

void write_checkpoint(const std::string& path, const CheckpointData& d) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // The HDF5 file is built in memory (core driver, no backing store) and its image written
  // here: every disk error is then ours to see (a full disk is DiskFull, exit 4), and HDF5 never
  // holds a half-written file open (closing one after a failed write crashed it at exit).
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0 || H5Pset_fapl_core(fapl, size_t(1) << 20, 0) < 0)
    throw CheckpointError(path + ": cannot set up the in-memory file");
  const hid_t f = H5Fcreate((path + ".image").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (f < 0) throw CheckpointError(path + ": cannot create the in-memory file");
  std::vector<char> image;
  try {
    for (const char* g : {"/s", "/t", "/f", "/i", "/d"}) {
      const hid_t gid = H5Gcreate2(f, g, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (gid < 0) throw CheckpointError("cannot create group");
      H5Gclose(gid);
    }
    for (const auto& [k, v] : d.scalars) write_ds(f, "/s/" + k, H5T_NATIVE_DOUBLE, &v, 1);
    for (const auto& [k, v] : d.strings)
      write_ds(f, "/t/" + k, H5T_NATIVE_UCHAR, v.data(), v.size());
    for (const auto& [k, v] : d.f32) write_ds(f, "/f/" + k, H5T_NATIVE_FLOAT, v.data(), v.size());
    for (const auto& [k, v] : d.i32) write_ds(f, "/i/" + k, H5T_NATIVE_INT32, v.data(), v.size());
    for (const auto& [k, v] : d.f64) write_ds(f, "/d/" + k, H5T_NATIVE_DOUBLE, v.data(), v.size());
    const uint64_t sum = checksum(d);
    write_ds(f, "/checksum", H5T_NATIVE_UINT64, &sum, 1);  // last: its presence marks a whole file
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) throw CheckpointError(path + ": cannot flush");
    const ssize_t size = H5Fget_file_image(f, nullptr, 0);
    if (size <= 0) throw CheckpointError(path + ": cannot get the file image");
    image.resize(size_t(size));
    if (H5Fget_file_image(f, image.data(), image.size()) != size)
      throw CheckpointError(path + ": cannot get the file image");
  } catch (...) {
    H5Fclose(f);
    throw;
  }
  H5Fclose(f);
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) {
    const int err = errno;
    if (errno_is_disk_full(err)) throw DiskFull("disk full: cannot create " + tmp);
    throw CheckpointError(tmp + ": cannot create: " + std::strerror(err));
  }
  const bool ok = write_all(fd, image.data(), image.size()) && ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) {
    std::remove(tmp.c_str());
    if (errno_is_disk_full(err))
      throw DiskFull("disk full: cannot write " + tmp + ": " + std::strerror(err));
    throw CheckpointError(tmp + ": cannot write: " + std::strerror(err));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw CheckpointError(path + ": cannot rename: " + ec.message());
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  fsync_path(dir.empty() ? std::string(".") : dir.string(), true);
}

CheckpointData read_checkpoint(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw CheckpointError(path + ": not a readable HDF5 file (truncated?)");
  CheckpointData d;
  try {
    for (const std::string& k : names_in(f, "/s"))
      d.scalars[k] = read_ds<double>(f, "/s/" + k, H5T_NATIVE_DOUBLE).at(0);
    for (const std::string& k : names_in(f, "/t")) {
      const auto v = read_ds<unsigned char>(f, "/t/" + k, H5T_NATIVE_UCHAR);
      d.strings[k] = std::string(v.begin(), v.end());
    }
    for (const std::string& k : names_in(f, "/f"))
      d.f32[k] = read_ds<float>(f, "/f/" + k, H5T_NATIVE_FLOAT);
    for (const std::string& k : names_in(f, "/i"))
      d.i32[k] = read_ds<int32_t>(f, "/i/" + k, H5T_NATIVE_INT32);
    for (const std::string& k : names_in(f, "/d"))
      d.f64[k] = read_ds<double>(f, "/d/" + k, H5T_NATIVE_DOUBLE);
    const auto sum = read_ds<uint64_t>(f, "/checksum", H5T_NATIVE_UINT64);
    if (sum.size() != 1 || sum[0] != checksum(d))
      throw CheckpointError(path + ": checksum mismatch (corrupt)");
  } catch (const CheckpointError& e) {
    H5Fclose(f);
    const std::string what = e.what();
    throw CheckpointError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  } catch (const std::exception& e) {
    H5Fclose(f);
    throw CheckpointError(path + ": " + e.what());
  }
  H5Fclose(f);
  return d;
}

#else
bool checkpoints_available() { return false; }
void write_checkpoint(const std::string& path, const CheckpointData&) {
  throw CheckpointError(path + ": this build has no HDF5 (checkpoints disabled)");
}
CheckpointData read_checkpoint(const std::string& path) {
  throw CheckpointError(path + ": this build has no HDF5 (checkpoints disabled)");
}
#endif

}  // namespace ferro
