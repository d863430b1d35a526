#pragma once
/// SceneStore: one scene's files under the data directory — `snapshot.json` (the whole state at
/// some revision, replaced atomically: temp file, fsync, rename, fsync of the directory) and
/// `journal.jsonl` (one line per accepted edit since that snapshot, each the whole state after the
/// edit). Recovery takes the snapshot and the last complete journal line; a torn last line (a
/// crash mid-write) is ignored and cut off when the store is opened again, and a failed append
/// is cut off at once, so the journal never holds garbage before a good line. Records are whole
/// states rather than commands so that recovery never re-runs a solve (whose result could depend on
/// a time cap) and is exact.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace stance {

/// A write that did not reach the disk (full disk, I/O error); what was being stored is not
/// stored, and the edit must not be acknowledged.
class StorageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SceneStore {
 public:
  /// A store in `dir` (created with its parents when missing); a torn last journal record is cut
  /// off. Throws StorageError.
  explicit SceneStore(std::filesystem::path dir);
  ~SceneStore();
  SceneStore(const SceneStore&) = delete;
  SceneStore& operator=(const SceneStore&) = delete;

  /// Appends `state` (one JSON line); with `sync`, fdatasync before returning. Throws
  /// StorageError, leaving the journal as it was. Compacts into a new snapshot every
  /// `compact_every` records (a compaction that fails is logged and tried again at the next
  /// record: the edit is stored all the same). Returns false, writing nothing, once the store was
  /// removed, and for a state appended without `sync` whose `rev` is below the newest this store
  /// appended (a journal writer that serialised it before a newer edit was stored).
  ///
  /// The store may be used from several threads (the scene's strand and the journal writer): its
  /// operations take turns.
  bool append(const nlohmann::json& state, bool sync);
  /// Replaces the snapshot with `state` atomically and empties the journal.
  void snapshot(const nlohmann::json& state);
  /// The newest state stored in `dir`: the last complete journal line, else the snapshot; nullopt
  /// when there is neither. A line that is not JSON (torn) is skipped.
  static std::optional<nlohmann::json> load(const std::filesystem::path& dir);
  /// Deletes the scene's files and directory: renames the directory to `kRemovedPrefix` + its
  /// name (synced), then removes that. Throws StorageError when the rename fails (the scene's
  /// files are then as they were).
  void remove();
  /// Whether `dir` is what a remove() interrupted by a crash left behind (to be deleted, never
  /// restored).
  static bool is_removed(const std::filesystem::path& dir);
  static constexpr std::string_view kRemovedPrefix = ".removed-";

  const std::filesystem::path& dir() const { return dir_; }
  std::size_t records() const;
  static constexpr std::size_t compact_every = 256;

 private:
  void open_journal();
  void snapshot_locked(const nlohmann::json& state);
  void cut_torn_tail(const std::filesystem::path& path);
  std::filesystem::path dir_;
  mutable std::mutex mutex_;  // guards everything below
  int journal_fd_ = -1;
  std::size_t records_ = 0;       ///< journal lines since the snapshot
  std::uint64_t newest_rev_ = 0;  ///< the newest rev this store appended (0: none)
  bool removed_ = false;
};

}  // namespace stance
