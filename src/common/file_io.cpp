#include "robobim/common/file_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace robobim {
namespace {

std::string describe(const std::string& what, const std::string& path) {
  return what + " '" + path + "'";
}

// A unique temporary name beside `path`, so that rename() stays on one file
// system and is atomic.
std::string temporaryName(const std::string& path) {
  static unsigned counter = 0;
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(++counter);
}

void syncAndRename(const std::string& tmp, const std::string& path) {
  // fsync the data before the rename makes it visible: after a power loss the
  // file is either the old one or the complete new one.
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write '" + path + "': rename failed: " + why);
  }
}

}  // namespace

uint64_t regularFileSize(const std::string& path, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw std::runtime_error("cannot read " + describe(what, path) + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode))
    throw std::runtime_error("cannot read " + describe(what, path) + ": it is a directory, not a file");
  if (!S_ISREG(st.st_mode))
    throw std::runtime_error("cannot read " + describe(what, path) + ": not a regular file");
  return static_cast<uint64_t>(st.st_size);
}

std::string readFile(const std::string& path, const std::string& what, uint64_t max_bytes) {
  const uint64_t size = regularFileSize(path, what);
  if (size > max_bytes)
    throw std::runtime_error("cannot read " + describe(what, path) + ": " + std::to_string(size) +
                             " bytes, more than the limit of " + std::to_string(max_bytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + describe(what, path) + ": " + std::strerror(errno));
  std::string content;
  content.resize(static_cast<size_t>(size));
  in.read(&content[0], static_cast<std::streamsize>(size));
  if (static_cast<uint64_t>(in.gcount()) != size)
    throw std::runtime_error("cannot read " + describe(what, path) + ": short read");
  return content;
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  AtomicFileWriter w(path);
  w.stream().write(content.data(), static_cast<std::streamsize>(content.size()));
  w.commit();
}

AtomicFileWriter::AtomicFileWriter(const std::string& path, bool binary)
    : path_(path), tmp_(temporaryName(path)) {
  if (path.empty()) throw std::runtime_error("cannot write: empty output path");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw std::runtime_error("cannot write '" + path + "': it is a directory");
  out_.open(tmp_, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
  if (!out_) {
    const std::string why = std::strerror(errno);
    throw std::runtime_error("cannot write '" + path + "': " + why);
  }
}

AtomicFileWriter::~AtomicFileWriter() { abandon(); }

void AtomicFileWriter::commit() {
  if (done_) throw std::runtime_error("cannot write '" + path_ + "': already committed or abandoned");
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) {
    abandon();
    throw std::runtime_error("cannot write '" + path_ + "': write failed (disk full or file too large?)");
  }
  done_ = true;
  syncAndRename(tmp_, path_);
}

void AtomicFileWriter::abandon() {
  if (done_) return;
  done_ = true;
  if (out_.is_open()) out_.close();
  std::remove(tmp_.c_str());
}

void removeFileQuietly(const std::string& path) {
  if (!path.empty()) std::remove(path.c_str());
}

}  // namespace robobim
