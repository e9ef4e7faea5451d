#include "assemble/learn/report.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "assemble/io/atomic_file.h"

namespace assemble::learn {
namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

// A "nice" tick step for a range (1, 2 or 5 times a power of ten).
double TickStep(double range) {
  if (!(range > 0)) return 1;
  const double raw = range / 5;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

constexpr const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                   "#8c564b"};

}  // namespace

std::string LineChartSvg(const std::string& title, const std::string& x_label,
                         const std::vector<double>& x, const std::vector<ChartSeries>& series) {
  const double width = 560, height = 320, left = 60, right = 150, top = 30, bottom = 45;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  for (double v : x) {
    xmin = std::min(xmin, v);
    xmax = std::max(xmax, v);
  }
  for (const ChartSeries& s : series) {
    for (double v : s.y) {
      if (!std::isfinite(v)) continue;
      ymin = std::min(ymin, v);
      ymax = std::max(ymax, v);
    }
  }
  if (!std::isfinite(xmin)) xmin = 0, xmax = 1;
  if (!std::isfinite(ymin)) ymin = 0, ymax = 1;
  if (xmax == xmin) xmax = xmin + 1;
  ymin = std::min(ymin, 0.0);
  if (ymax == ymin) ymax = ymin + 1;
  const double pw = width - left - right, ph = height - top - bottom;
  const auto X = [&](double v) { return left + (v - xmin) / (xmax - xmin) * pw; };
  const auto Y = [&](double v) { return top + ph - (v - ymin) / (ymax - ymin) * ph; };
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} "
      "{1}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/>\n<text x=\"{2}\" y=\"18\" font-size=\"13\">{3}</text>\n",
      width, height, left, Escape(title));
  svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
                     "stroke=\"#888\"/>\n",
                     left, top, pw, ph);
  const double ystep = TickStep(ymax - ymin);
  for (double t = std::ceil(ymin / ystep) * ystep; t <= ymax + 1e-9 * ystep; t += ystep) {
    svg += fmt::format("<line x1=\"{0}\" x2=\"{1}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"#eee\"/>"
                       "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5:.4g}</text>\n",
                       left, left + pw, Y(t), left - 4, Y(t) + 4, t);
  }
  const double xstep = std::max(TickStep(xmax - xmin), x.size() > 1 ? 0.0 : 1.0);
  for (double t = std::ceil(xmin / xstep) * xstep; t <= xmax + 1e-9 * xstep; t += xstep) {
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{:.4g}</text>\n", X(t),
                       top + ph + 15, t);
  }
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", left + pw / 2,
                     height - 8, Escape(x_label));
  for (std::size_t s = 0; s < series.size(); ++s) {
    const char* color = kColors[s % std::size(kColors)];
    std::string points;
    for (std::size_t i = 0; i < x.size() && i < series[s].y.size(); ++i) {
      if (!std::isfinite(series[s].y[i])) continue;
      points += fmt::format("{:.1f},{:.1f} ", X(x[i]), Y(series[s].y[i]));
      svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" fill=\"{}\"/>", X(x[i]),
                         Y(series[s].y[i]), color);
    }
    svg += fmt::format("\n<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" "
                       "points=\"{}\"/>\n",
                       color, points);
    const double ly = top + 12 + 16 * static_cast<double>(s);
    svg += fmt::format("<line x1=\"{0}\" x2=\"{1}\" y1=\"{2}\" y2=\"{2}\" stroke=\"{3}\" "
                       "stroke-width=\"2\"/><text x=\"{4}\" y=\"{5}\">{6}</text>\n",
                       left + pw + 10, left + pw + 28, ly, color, left + pw + 32, ly + 4,
                       Escape(series[s].name));
  }
  svg += "</svg>\n";
  return svg;
}

std::string HistoryToJson(const std::vector<EpochMetrics>& history) {
  nlohmann::json list = nlohmann::json::array();
  for (const EpochMetrics& m : history) {
    list.push_back({{"epoch", m.epoch},
                    {"steps", m.steps},
                    {"lr", m.lr},
                    {"loss", m.loss},
                    {"prob_loss", m.prob_loss},
                    {"aux_loss", m.aux_loss},
                    {"train_acc", m.train_acc},
                    {"val_loss", m.val_loss},
                    {"val_acc", m.val_acc},
                    {"seconds", m.seconds}});
  }
  return list.dump();
}

std::vector<EpochMetrics> HistoryFromJson(const std::string& text, const std::string& source) {
  std::vector<EpochMetrics> history;
  try {
    for (const nlohmann::json& j : nlohmann::json::parse(text)) {
      EpochMetrics m;
      m.epoch = j.at("epoch").get<int>();
      m.steps = j.at("steps").get<std::int64_t>();
      m.lr = j.at("lr").get<double>();
      m.loss = j.at("loss").get<double>();
      m.prob_loss = j.at("prob_loss").get<double>();
      m.aux_loss = j.at("aux_loss").get<double>();
      m.train_acc = j.at("train_acc").get<double>();
      m.val_loss = j.at("val_loss").get<double>();
      m.val_acc = j.at("val_acc").get<double>();
      m.seconds = j.at("seconds").get<double>();
      history.push_back(m);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: bad training history ({})", source, e.what()));
  }
  return history;
}

void WriteTrainingOutputs(const std::filesystem::path& outdir,
                          const std::vector<EpochMetrics>& history,
                          const std::string& summary_json) {
  std::string csv = "epoch,steps,lr,loss,prob_loss,aux_loss,train_acc,val_loss,val_acc,seconds\n";
  for (const EpochMetrics& m : history) {
    csv += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3f}\n", m.epoch,
                       m.steps, m.lr, m.loss, m.prob_loss, m.aux_loss, m.train_acc, m.val_loss,
                       m.val_acc, m.seconds);
  }
  io::WriteFileAtomically(outdir / "metrics.csv", csv);
  nlohmann::json metrics;
  metrics["format"] = "assemble-past-metrics/1";
  metrics["summary"] = nlohmann::json::parse(summary_json.empty() ? "{}" : summary_json);
  metrics["epochs"] = nlohmann::json::parse(HistoryToJson(history));
  io::WriteFileAtomically(outdir / "metrics.json", metrics.dump(2) + "\n");

  std::vector<double> x;
  ChartSeries loss{"train loss", {}}, prob{"train prob MSE", {}}, vloss{"val prob MSE", {}};
  ChartSeries aux{"train aux loss", {}};
  ChartSeries tacc{"train 1-Acc", {}}, vacc{"val 1-Acc", {}};
  for (const EpochMetrics& m : history) {
    x.push_back(m.epoch);
    loss.y.push_back(m.loss);
    prob.y.push_back(m.prob_loss);
    vloss.y.push_back(m.val_loss);
    aux.y.push_back(m.aux_loss);
    tacc.y.push_back(100 * m.train_acc);
    vacc.y.push_back(100 * m.val_acc);
  }
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>PAST training</title>"
      "<style>body{font-family:sans-serif;margin:2em}td,th{padding:2px 8px;text-align:right}"
      "</style></head><body>\n<h1>PAST training report</h1>\n<pre>" +
      Escape(summary_json) + "</pre>\n";
  html += LineChartSvg("Loss", "epoch", x, {loss, prob, vloss});
  html += LineChartSvg("Auxiliary loss", "epoch", x, {aux});
  html += LineChartSvg("1-Acc (%)", "epoch", x, {tacc, vacc});
  html += "<table><tr><th>epoch</th><th>lr</th><th>loss</th><th>prob</th><th>aux</th><th>train "
          "1-Acc</th><th>val loss</th><th>val 1-Acc</th><th>s</th></tr>\n";
  for (const EpochMetrics& m : history) {
    html += fmt::format(
        "<tr><td>{}</td><td>{:.2e}</td><td>{:.4f}</td><td>{:.4f}</td><td>{:.4f}</td><td>{:.1f}%"
        "</td><td>{:.4f}</td><td>{:.1f}%</td><td>{:.1f}</td></tr>\n",
        m.epoch, m.lr, m.loss, m.prob_loss, m.aux_loss, 100 * m.train_acc, m.val_loss,
        100 * m.val_acc, m.seconds);
  }
  html += "</table></body></html>\n";
  io::WriteFileAtomically(outdir / "report.html", html);
}

}  // namespace assemble::learn
