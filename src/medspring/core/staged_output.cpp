#include "medspring/core/staged_output.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"

namespace fs = std::filesystem;

namespace medspring {

fs::path temporary_sibling(const fs::path& path) {
  static std::atomic<int> counter{0};
  const std::string name = path.filename().string();
  // Split at the first dot so ".nii.gz" and ".vtp" both survive as the last part.
  const auto dot = name.find('.', 1);
  const std::string stem = dot == std::string::npos ? name : name.substr(0, dot);
  const std::string ext = dot == std::string::npos ? "" : name.substr(dot);
  const std::string tmp =
      "." + stem + ".partial-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + ext;
  return path.parent_path() / tmp;
}

StagedOutput::StagedOutput(fs::path directory) : m_directory(std::move(directory)) {}

StagedOutput::~StagedOutput() {
  if (m_committed) return;
  std::error_code ec;
  for (const auto& [tmp, final] : m_files) fs::remove(tmp, ec);
  // Subfolders this object made (frames/, snapshots/), deepest first, when left empty.
  for (auto it = m_created_subfolders.rbegin(); it != m_created_subfolders.rend(); ++it)
    if (fs::is_empty(*it, ec)) fs::remove(*it, ec);
  if (m_created_directory && fs::is_empty(m_directory, ec)) fs::remove(m_directory, ec);
}

fs::path StagedOutput::stage(const std::string& name) {
  const fs::path final = m_directory / name;
  std::error_code ec;
  if (!fs::exists(m_directory, ec)) {
    if (!fs::create_directories(m_directory, ec) || ec)
      throw InputError(m_directory.string(),
                       "cannot create the output folder (" + ec.message() + ")");
    m_created_directory = true;
  } else if (!fs::is_directory(m_directory, ec)) {
    throw InputError(m_directory.string(), "exists and is not a folder; expected an output folder");
  }
  if (final.has_parent_path() && !fs::exists(final.parent_path(), ec)) {
    // Remember each folder made on the way down, so the destructor can take them back.
    std::vector<fs::path> missing;
    for (fs::path p = final.parent_path(); !p.empty() && p != m_directory && !fs::exists(p, ec);
         p = p.parent_path())
      missing.push_back(p);
    fs::create_directories(final.parent_path(), ec);
    m_created_subfolders.insert(m_created_subfolders.end(), missing.rbegin(), missing.rend());
  }
  const fs::path tmp = temporary_sibling(final);
  m_files.emplace_back(tmp, final);
  return tmp;
}

void StagedOutput::commit() {
  for (const auto& [tmp, final] : m_files) {
    std::error_code ec;
    if (!fs::exists(tmp, ec))
      throw InputError(final.string(), "was staged but never written (internal error)");
    fs::rename(tmp, final, ec);
    if (ec)
      throw InputError(final.string(),
                       "cannot move the finished file into place (" + ec.message() + ")");
  }
  m_committed = true;
}

namespace {

// Writes `content` to `tmp` exactly; on failure removes it and names `shown` in the error.
void write_whole(const fs::path& tmp, const fs::path& shown, const std::string& content) {
  std::ofstream out(tmp, std::ios::binary);
  if (!out) throw InputError(shown.string(), "cannot open for writing");
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.close();
  if (!out) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError(shown.string(), "write failed (disk full?)");
  }
}

}  // namespace

void StagedOutput::write(const std::string& name, const std::string& content) {
  write_whole(stage(name), final_path(name), content);
}

namespace {

// Moves every entry of `from` into `to`, replacing what `to` has of the same name.
void restore_entries(const fs::path& from, const fs::path& to, std::error_code& ec) {
  for (const auto& e : fs::directory_iterator(from, ec)) {
    const fs::path target = to / e.path().filename();
    std::error_code rm;
    fs::remove_all(target, rm);
    fs::rename(e.path(), target, ec);
    if (ec) return;
  }
  if (!ec) fs::remove(from, ec);
}

}  // namespace

FolderEntriesTransaction::FolderEntriesTransaction(fs::path directory,
                                                   std::vector<std::string> entries)
    : m_directory(std::move(directory)), m_entries(std::move(entries)) {
  std::error_code ec;
  if (!fs::exists(m_directory, ec)) {
    if (!fs::create_directories(m_directory, ec) || ec)
      throw InputError(m_directory.string(),
                       "cannot create the output folder (" + ec.message() + ")");
    m_created_directory = true;
    return;
  }
  if (!fs::is_directory(m_directory, ec))
    throw InputError(m_directory.string(), "exists and is not a folder; expected an output folder");
  if (fs::exists(backup(), ec)) {
    logger().warn("{}: an earlier run was interrupted; putting back the results from before it",
                  m_directory.string());
    restore_entries(backup(), m_directory, ec);
    if (ec)
      throw InputError(backup().string(),
                       "cannot put the earlier results back (" + ec.message() + ")");
  }
  for (const std::string& name : m_entries) {
    const fs::path entry = m_directory / name;
    if (!fs::exists(fs::symlink_status(entry, ec))) continue;
    fs::create_directories(backup(), ec);
    fs::rename(entry, backup() / name, ec);
    if (ec) {
      const std::string why = ec.message();
      restore_entries(backup(), m_directory, ec);  // the entries moved so far go back now
      throw InputError(entry.string(), "cannot move the previous result aside (" + why + ")");
    }
  }
}

FolderEntriesTransaction::~FolderEntriesTransaction() {
  if (m_committed) return;
  std::error_code ec;
  for (const std::string& name : m_entries) fs::remove_all(m_directory / name, ec);
  if (fs::exists(backup(), ec)) {
    std::error_code restored;
    restore_entries(backup(), m_directory, restored);
    if (restored)
      logger().error("{}: could not put the previous results back ({}); they are in {}",
                     m_directory.string(), restored.message(), backup().string());
  }
  if (m_created_directory && fs::is_empty(m_directory, ec)) fs::remove(m_directory, ec);
}

void FolderEntriesTransaction::commit() {
  std::error_code ec;
  fs::remove_all(backup(), ec);
  m_committed = true;
}

void write_file_atomic(const fs::path& path, const std::string& content) {
  const fs::path tmp = temporary_sibling(path);
  write_whole(tmp, path, content);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path.string(), "cannot move the finished file into place");
  }
}

}  // namespace medspring
