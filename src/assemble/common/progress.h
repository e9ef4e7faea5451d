#pragma once

#include <cstddef>
#include <string>

namespace assemble {

/// A one-line progress bar (`label [#####     ] 40% 4/10`) redrawn in place on stderr, shown only
/// when stderr is a terminal; otherwise silent. Hand-written: Debian 12 packages no C++
/// progress-bar library. Not thread-safe: call Update from one thread.
class ProgressBar {
 public:
  ProgressBar(std::string label, std::size_t total);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Update(std::size_t done, const std::string& note = "");
  void Finish();

 private:
  std::string label_;
  std::size_t total_;
  bool enabled_;
  bool finished_ = false;
};

}  // namespace assemble
