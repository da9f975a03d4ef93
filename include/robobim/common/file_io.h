// Reading whole files and writing every output file atomically: the content
// goes to a temporary name in the destination's folder and is renamed over
// the destination only when it is complete, so a crash, a full disk or a
// failing writer never leaves half a file and never destroys the previous
// good one. The one place for this in RoboBIM (issue 12); ROS-free.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

namespace robobim {

// The whole file. Throws std::runtime_error "cannot read <what> 'PATH': why"
// (missing, a directory, unreadable, larger than max_bytes — checked before
// anything is read). `what` names the file's role in the message, e.g.
// "URDF" or "world file".
std::string readFile(const std::string& path, const std::string& what = "file", uint64_t max_bytes = UINT64_MAX);

// Size in bytes of a regular file; throws like readFile when it is not one.
uint64_t regularFileSize(const std::string& path, const std::string& what = "file");

// Writes `content` to PATH atomically (temporary file + fsync + rename).
// Throws std::runtime_error naming the path on any failure; the destination
// is then untouched and no temporary file is left.
void writeFileAtomic(const std::string& path, const std::string& content);

// A streaming atomic writer for large outputs (clouds, maps, bags of
// numbers): write to stream(), then commit(). Destroyed without commit()
// (an exception, an early return), it removes its temporary file and leaves
// the destination as it was.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path, bool binary = true);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  std::ostream& stream() { return out_; }
  const std::string& path() const { return path_; }
  const std::string& temporaryPath() const { return tmp_; }
  // Flushes, syncs and renames; throws std::runtime_error on failure (the
  // temporary file is removed, the destination untouched).
  void commit();
  // Removes the temporary file now (also done by the destructor).
  void abandon();

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool done_ = false;
};

// Removes PATH if it exists; never throws (for clean-up paths).
void removeFileQuietly(const std::string& path);

}  // namespace robobim
