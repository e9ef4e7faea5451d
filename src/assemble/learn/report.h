#pragma once

// Plain-text outputs of training and evaluation: the metrics files, SVG line charts and the
// training report page. No torch.

#include <filesystem>
#include <string>
#include <vector>

#include "assemble/learn/train.h"

namespace assemble::learn {

/// One line of a chart: y values at the shared x values (NaN = no point).
struct ChartSeries {
  std::string name;
  std::vector<double> y;
};

/// A self-contained SVG line chart (axes, ticks, legend), for inline use in HTML or as a file.
std::string LineChartSvg(const std::string& title, const std::string& x_label,
                         const std::vector<double>& x, const std::vector<ChartSeries>& series);

/// The per-epoch history as JSON (metrics.json's "epochs") and back (checkpoints keep it);
/// parsing throws InputError naming `source`.
std::string HistoryToJson(const std::vector<EpochMetrics>& history);
std::vector<EpochMetrics> HistoryFromJson(const std::string& json, const std::string& source);

/// Writes OUTDIR/metrics.csv, OUTDIR/metrics.json and OUTDIR/report.html (loss and accuracy
/// curves as inline SVG), each atomically. `summary` is shown at the top of the page and stored
/// in metrics.json ("summary", a JSON object text).
void WriteTrainingOutputs(const std::filesystem::path& outdir,
                          const std::vector<EpochMetrics>& history, const std::string& summary_json);

}  // namespace assemble::learn
