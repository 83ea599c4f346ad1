#pragma once
/// @file staged_output.hpp
/// @brief Outputs that appear whole or not at all.
///
/// Every file is written under a temporary name next to its final one and renamed into place
/// only when the whole command has succeeded, so an error or an interruption never leaves a
/// half-written file that looks complete.

#include <filesystem>
#include <string>
#include <vector>

namespace medspring {

/// @brief A set of output files committed together.
///
/// stage() hands out a temporary path to write to; commit() renames every staged file to its
/// final name; the destructor removes whatever was staged but not committed, and the output
/// folder too if this object created it and it is left empty.
class StagedOutput {
 public:
  /// @param directory the output folder; created on the first stage() if missing
  explicit StagedOutput(std::filesystem::path directory);
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  /// @brief Returns the temporary path to write `name` (relative to the folder) to.
  /// The temporary keeps the final extension, so libraries that pick a format by extension work.
  std::filesystem::path stage(const std::string& name);
  /// @brief Stages `name` and writes `content` to it.
  /// @throws InputError naming the file when it cannot be written whole
  void write(const std::string& name, const std::string& content);
  /// @brief Renames every staged file into place.
  /// @throws InputError naming the file that could not be renamed
  void commit();
  /// @brief The final path of `name`.
  std::filesystem::path final_path(const std::string& name) const { return m_directory / name; }
  const std::filesystem::path& directory() const { return m_directory; }

 private:
  std::filesystem::path m_directory;
  bool m_created_directory = false;
  std::vector<std::filesystem::path> m_created_subfolders;  // shallowest first
  bool m_committed = false;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> m_files;  // temporary, final
};

/// @brief Entries (files or folders) of one folder that a command of several stages rewrites,
/// replaced together or not at all.
///
/// Each stage commits its own outputs as it goes (StagedOutput), so a later stage's failure
/// would leave the earlier stages' new results beside a previous run's, or alone. This moves
/// any of the entries already there aside, into `directory/.medspring-previous`, when it is
/// made; commit() deletes them once every stage has succeeded. Without a commit (an error), the
/// destructor deletes what the stages wrote and puts the previous entries back, and removes the
/// folder if it made it and nothing else is in it. A backup that an interrupted run left behind
/// is restored first.
/// Other files in the folder are never touched.
class FolderEntriesTransaction {
 public:
  /// @throws InputError naming the folder when it cannot be made or an entry cannot be moved
  FolderEntriesTransaction(std::filesystem::path directory, std::vector<std::string> entries);
  ~FolderEntriesTransaction();
  FolderEntriesTransaction(const FolderEntriesTransaction&) = delete;
  FolderEntriesTransaction& operator=(const FolderEntriesTransaction&) = delete;

  /// @brief Keeps what the stages wrote and deletes the previous entries.
  void commit();
  /// @brief The folder previous entries are kept in until commit().
  std::filesystem::path backup() const { return m_directory / ".medspring-previous"; }

 private:
  std::filesystem::path m_directory;
  std::vector<std::string> m_entries;
  bool m_created_directory = false;
  bool m_committed = false;
};

/// @brief Writes `content` to `path` through a temporary file and a rename.
/// @throws InputError when the file cannot be written
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

/// @brief A temporary sibling of `path` that keeps its full extension (".nii.gz" stays last).
std::filesystem::path temporary_sibling(const std::filesystem::path& path);

}  // namespace medspring
