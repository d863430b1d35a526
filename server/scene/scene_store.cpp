#include "scene/scene_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

namespace stance {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& what, const fs::path& path, int err) {
  throw StorageError(what + " " + path.string() + ": " + std::strerror(err));
}

void write_all(int fd, const std::string& text, const fs::path& path) {
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", path, errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void sync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail("cannot open", dir, errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) fail("cannot sync", dir, err);
}

std::uint64_t rev_of(const nlohmann::json& state) {
  const auto it = state.find("rev");
  if (it == state.end() || !it->is_number_integer()) return 0;
  return it->is_number_unsigned() || it->get<std::int64_t>() >= 0 ? it->get<std::uint64_t>() : 0;
}

}  // namespace

SceneStore::SceneStore(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw StorageError("cannot create " + dir_.string() + ": " + ec.message());
  open_journal();
}

SceneStore::~SceneStore() {
  if (journal_fd_ >= 0) ::close(journal_fd_);
}

void SceneStore::open_journal() {
  const fs::path path = dir_ / "journal.jsonl";
  journal_fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (journal_fd_ < 0) fail("cannot open", path, errno);
  cut_torn_tail(path);
}

// A record torn by a crash mid-write (bytes after the last newline) is cut off before anything is
// appended: glued to it, the next record would not parse and recovery would skip an edit that
// was acknowledged.
void SceneStore::cut_torn_tail(const fs::path& path) {
  const off_t size = ::lseek(journal_fd_, 0, SEEK_END);
  if (size < 0) fail("cannot read", path, errno);
  off_t end = size;  // one past the last newline, once found
  char chunk[4096];
  while (end > 0) {
    const off_t from = std::max<off_t>(0, end - static_cast<off_t>(sizeof chunk));
    const ssize_t n = ::pread(journal_fd_, chunk, static_cast<std::size_t>(end - from), from);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot read", path, errno);
    }
    const char* nl = static_cast<const char*>(::memrchr(chunk, '\n', static_cast<std::size_t>(n)));
    if (nl != nullptr) {
      end = from + (nl - chunk) + 1;
      break;
    }
    end = from;
  }
  if (end == size) return;
  if (::ftruncate(journal_fd_, end) != 0 || ::fdatasync(journal_fd_) != 0) {
    fail("cannot cut the torn record off", path, errno);
  }
}

bool SceneStore::append(const nlohmann::json& state, bool sync) {
  std::lock_guard lock(mutex_);
  const std::uint64_t rev = rev_of(state);
  if (removed_ || (!sync && rev < newest_rev_)) return false;
  const fs::path path = dir_ / "journal.jsonl";
  const off_t before = ::lseek(journal_fd_, 0, SEEK_END);
  std::string line = state.dump();
  line += '\n';
  try {
    write_all(journal_fd_, line, path);
    if (sync && ::fdatasync(journal_fd_) != 0) fail("cannot sync", path, errno);
  } catch (const StorageError&) {
    // Cut a partial line off so that the next good record is not glued to it.
    if (before >= 0 && ::ftruncate(journal_fd_, before) != 0) {
      // Nothing more can be done; load() skips a line that is not JSON.
    }
    throw;
  }
  newest_rev_ = std::max(newest_rev_, rev);
  if (++records_ >= compact_every) {
    // The edit is stored (its line is in the journal); a compaction that fails leaves the journal
    // as it was and is tried again at the next record, so it must not fail the edit.
    try {
      snapshot_locked(state);
    } catch (const StorageError& err) {
      spdlog::warn("{}: compaction failed, kept the journal: {}", dir_.string(), err.what());
    }
  }
  return true;
}

void SceneStore::snapshot(const nlohmann::json& state) {
  std::lock_guard lock(mutex_);
  snapshot_locked(state);
}

std::size_t SceneStore::records() const {
  std::lock_guard lock(mutex_);
  return records_;
}

void SceneStore::snapshot_locked(const nlohmann::json& state) {
  const fs::path tmp = dir_ / "snapshot.json.tmp";
  const fs::path path = dir_ / "snapshot.json";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot open", tmp, errno);
  try {
    write_all(fd, state.dump() + "\n", tmp);
    if (::fsync(fd) != 0) fail("cannot sync", tmp, errno);
  } catch (const StorageError&) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot rename", tmp, errno);
  sync_dir(dir_);
  // The snapshot now holds everything: start an empty journal.
  if (::ftruncate(journal_fd_, 0) != 0) fail("cannot truncate", dir_ / "journal.jsonl", errno);
  records_ = 0;
}

std::optional<nlohmann::json> SceneStore::load(const fs::path& dir) {
  std::optional<nlohmann::json> newest;
  {
    std::ifstream in(dir / "snapshot.json");
    if (in) {
      std::stringstream text;
      text << in.rdbuf();
      auto j = nlohmann::json::parse(text.str(), nullptr, false);
      if (!j.is_discarded()) newest = std::move(j);
    }
  }
  // Only a regular file is a journal (a device or a directory in its place is not read).
  std::error_code ec;
  if (!fs::is_regular_file(dir / "journal.jsonl", ec)) return newest;
  std::ifstream journal(dir / "journal.jsonl");
  std::string line;
  while (std::getline(journal, line)) {
    if (journal.eof()) break;  // no newline: a torn last record
    auto j = nlohmann::json::parse(line, nullptr, false);
    // A crash between a snapshot's rename and the journal's truncation leaves older lines
    // behind it: the newest revision wins, not the last line.
    if (!j.is_discarded() && (!newest || rev_of(j) >= rev_of(*newest))) newest = std::move(j);
  }
  return newest;
}

void SceneStore::remove() {
  std::lock_guard lock(mutex_);
  // Renamed away first, in one step that is synced, so that a crash mid-removal never leaves
  // half a scene (a snapshot without its journal) to be restored at an older revision.
  const fs::path gone =
      dir_.parent_path() / (std::string(kRemovedPrefix) + dir_.filename().string());
  std::error_code ec;
  fs::remove_all(gone, ec);
  fs::rename(dir_, gone, ec);
  if (ec) throw StorageError("cannot remove " + dir_.string() + ": " + ec.message());
  removed_ = true;
  if (journal_fd_ >= 0) ::close(journal_fd_);
  journal_fd_ = -1;
  try {
    sync_dir(dir_.parent_path());
  } catch (const StorageError&) {
    // The rename happened, so the scene is gone for this process and for a restart after a
    // crash; only a power cut before the directory reached the disk could bring it back.
  }
  fs::remove_all(gone, ec);
}

bool SceneStore::is_removed(const fs::path& dir) {
  return dir.filename().string().starts_with(kRemovedPrefix);
}

}  // namespace stance
