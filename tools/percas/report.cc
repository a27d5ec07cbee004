#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "commands.h"
#include "percentile.h"
#include "percas/error.h"
#include "percas/render/overlay.h"

namespace percas::cli {
namespace {

using json = nlohmann::ordered_json;  // steps keep the pipeline's order

// What the report keeps of one JSON line.
struct FrameRow {
  std::uint64_t frame = 0;
  std::string source;
  std::map<std::string, double> timing_ms;  // "total" and each step
  std::size_t objects = 0;
  struct Problem {
    std::string kind;  // failure, warning, dropped
    std::string step;
    std::string message;
  };
  std::vector<Problem> problems;
};

// Text and attribute values for HTML that is also well-formed XML.
std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default:
        // Control characters are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string Base64(const std::vector<unsigned char>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i], b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0, b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[v & 63] : '=';
  }
  return out;
}

std::string Ms(double v) {
  char text[32];
  std::snprintf(text, sizeof text, v < 10 ? "%.2f" : "%.1f", v);
  return text;
}

std::string Hex(const Rgb& c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c[0], c[1], c[2]);
  return text;
}

// Fills `steps` with the step names in the order the lines give them.
std::vector<FrameRow> ReadResults(const std::string& path, std::vector<std::string>& steps) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  std::vector<FrameRow> rows;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const json doc = json::parse(line, nullptr, false);
    if (doc.is_discarded() || !doc.is_object() || !doc.contains("timing_ms") || !doc["timing_ms"].is_object()) {
      throw Error(path + ":" + std::to_string(number) + ": not a line of percas run (a JSON object with timing_ms)");
    }
    FrameRow row;
    row.frame = doc.value("frame", static_cast<std::uint64_t>(rows.size()));
    row.source = doc.value("source", std::string());
    for (const auto& [step, ms] : doc["timing_ms"].items()) {
      if (!ms.is_number()) continue;
      row.timing_ms[step] = ms.get<double>();
      if (step != "total" && std::find(steps.begin(), steps.end(), step) == steps.end()) steps.push_back(step);
    }
    if (doc.contains("objects") && doc["objects"].is_array()) row.objects = doc["objects"].size();
    auto problems = [&](const char* key, const char* kind) {
      if (!doc.contains(key) || !doc[key].is_array()) return;
      for (const auto& p : doc[key]) {
        row.problems.push_back({kind, p.value("step", std::string()), p.value("message", std::string())});
      }
    };
    problems("failures", "failure");
    problems("warnings", "warning");
    if (doc.contains("dropped") && doc["dropped"].is_object()) {
      row.problems.push_back({"dropped", doc["dropped"].value("by", std::string()), doc["dropped"].value("reason", std::string())});
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

// Each series as a polyline over the frames; at most ~800 points per line
// (the highest value of each bucket, so that spikes stay visible).
std::string TimePlot(const std::vector<FrameRow>& rows, const std::vector<std::string>& series) {
  const double width = 860, height = 260, left = 48, right = 10, top = 10, bottom = 30;
  double max_ms = 0;
  for (const auto& r : rows) {
    for (const auto& s : series) {
      if (auto it = r.timing_ms.find(s); it != r.timing_ms.end()) max_ms = std::max(max_ms, it->second);
    }
  }
  if (max_ms <= 0) max_ms = 1;
  const std::size_t buckets = std::min<std::size_t>(rows.size(), 800);
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << " " << height << "\" role=\"img\" aria-label=\"time per step over the run\">";
  svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << width - left - right << "\" height=\""
      << height - top - bottom << "\" fill=\"#fafafa\" stroke=\"#ccc\"/>";
  for (int tick = 0; tick <= 4; ++tick) {
    const double y = top + (height - top - bottom) * (1 - tick / 4.0);
    svg << "<text x=\"" << left - 4 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">" << Ms(max_ms * tick / 4.0) << "</text>";
  }
  svg << "<text x=\"" << left << "\" y=\"" << height - 8 << "\">frame " << (rows.empty() ? 0 : rows.front().frame)
      << "</text><text x=\"" << width - right << "\" y=\"" << height - 8 << "\" text-anchor=\"end\">frame "
      << (rows.empty() ? 0 : rows.back().frame) << " (ms per frame)</text>";
  for (std::size_t k = 0; k < series.size(); ++k) {
    std::ostringstream points;
    for (std::size_t b = 0; b < buckets; ++b) {
      const std::size_t begin = b * rows.size() / buckets, end = (b + 1) * rows.size() / buckets;
      double v = -1;
      for (std::size_t i = begin; i < end; ++i) {
        if (auto it = rows[i].timing_ms.find(series[k]); it != rows[i].timing_ms.end()) v = std::max(v, it->second);
      }
      if (v < 0) continue;
      const double x = left + (buckets > 1 ? (width - left - right) * static_cast<double>(b) / static_cast<double>(buckets - 1) : 0);
      const double y = top + (height - top - bottom) * (1 - v / max_ms);
      points << (points.tellp() > 0 ? " " : "") << Ms(x) << "," << Ms(y);
    }
    const bool total = series[k] == "total";
    svg << "<polyline fill=\"none\" stroke=\"" << (total ? std::string("#222") : Hex(IndexColor(static_cast<int>(k) + 1)))
        << "\" stroke-width=\"" << (total ? 2 : 1.3) << "\" points=\"" << points.str() << "\"><title>"
        << Escape(series[k]) << "</title></polyline>";
  }
  svg << "</svg>";
  return svg.str();
}

std::string ObjectsPlot(const std::vector<FrameRow>& rows) {
  const double width = 860, height = 140, left = 48, right = 10, top = 10, bottom = 24;
  std::size_t max_objects = 1;
  for (const auto& r : rows) max_objects = std::max(max_objects, r.objects);
  const std::size_t buckets = std::min<std::size_t>(rows.size(), 800);
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << " " << height << "\" role=\"img\" aria-label=\"objects per frame\">";
  svg << "<text x=\"" << left - 4 << "\" y=\"" << top + 8 << "\" text-anchor=\"end\">" << max_objects << "</text>";
  svg << "<text x=\"" << left - 4 << "\" y=\"" << height - bottom << "\" text-anchor=\"end\">0</text>";
  const double bar = buckets ? (width - left - right) / static_cast<double>(buckets) : 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t begin = b * rows.size() / buckets, end = (b + 1) * rows.size() / buckets;
    std::size_t v = 0;
    for (std::size_t i = begin; i < end; ++i) v = std::max(v, rows[i].objects);
    const double h = (height - top - bottom) * static_cast<double>(v) / static_cast<double>(max_objects);
    svg << "<rect x=\"" << Ms(left + bar * static_cast<double>(b)) << "\" y=\"" << Ms(height - bottom - h)
        << "\" width=\"" << Ms(std::max(bar - 0.5, 0.5)) << "\" height=\"" << Ms(h) << "\" fill=\"#4a7fc1\"><title>frame "
        << rows[begin].frame << ": " << v << " objects</title></rect>";
  }
  svg << "</svg>";
  return svg.str();
}

// A thumbnail 160 px wide as a data URI; "" when the file is missing or unreadable.
std::string Thumbnail(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  try {
    const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (image.empty()) return {};
    cv::Mat small;
    const double scale = 160.0 / image.cols;
    cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<unsigned char> jpeg;
    cv::imencode(".jpg", small, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
    return "data:image/jpeg;base64," + Base64(jpeg);
  } catch (const cv::Exception&) {
    return {};
  }
}

constexpr const char* kStyle =
    "body{font:14px/1.4 system-ui,sans-serif;margin:24px;color:#222;max-width:1100px}"
    "table{border-collapse:collapse;margin:8px 0 16px}th,td{border:1px solid #ddd;padding:3px 8px;text-align:left}"
    "td.n{text-align:right;font-variant-numeric:tabular-nums}th{background:#f2f2f2}"
    ".plot text{font:11px sans-serif;fill:#555}.legend span{display:inline-block;margin-right:14px}"
    ".legend i{display:inline-block;width:14px;height:3px;vertical-align:middle;margin-right:4px}"
    ".thumbs{display:flex;flex-wrap:wrap;gap:8px}figure{margin:0;font-size:12px}figure img{display:block;border:1px solid #ccc}"
    ".failure{color:#b00020}.warning{color:#8a5a00}.dropped{color:#555}";

}  // namespace

int Report(const ReportArguments& args) {
  std::vector<std::string> series;  // the steps in pipeline order, then total
  const std::vector<FrameRow> rows = ReadResults(args.results, series);
  series.push_back("total");

  std::size_t with_failures = 0, with_warnings = 0, dropped = 0;
  for (const auto& r : rows) {
    bool f = false, w = false, d = false;
    for (const auto& p : r.problems) f |= p.kind == "failure", w |= p.kind == "warning", d |= p.kind == "dropped";
    with_failures += f, with_warnings += w, dropped += d;
  }
  const std::string title = args.title.empty() ? std::filesystem::path(args.results).filename().string() : args.title;

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/><title>percas report: " << Escape(title)
       << "</title><style>" << kStyle << "</style></head><body>\n";
  html << "<h1>percas run report: " << Escape(title) << "</h1>\n";
  html << "<p id=\"summary\">" << rows.size() << " frames";
  if (!rows.empty()) html << " (" << Escape(rows.front().source) << " … " << Escape(rows.back().source) << ")";
  html << "; " << dropped << " dropped; " << with_failures << " with step failures; " << with_warnings
       << " with warnings.</p>\n";

  html << "<h2>Time per step</h2>\n<table id=\"steps\"><thead><tr><th>step</th><th>frames</th><th>median ms</th>"
          "<th>p95 ms</th><th>max ms</th></tr></thead><tbody>\n";
  for (const auto& step : series) {
    std::vector<double> v;
    for (const auto& r : rows) {
      if (auto it = r.timing_ms.find(step); it != r.timing_ms.end()) v.push_back(it->second);
    }
    html << "<tr><td>" << Escape(step) << "</td><td class=\"n\">" << v.size() << "</td><td class=\"n\">"
         << Ms(Percentile(v, 0.5)) << "</td><td class=\"n\">" << Ms(Percentile(v, 0.95)) << "</td><td class=\"n\">"
         << Ms(v.empty() ? 0 : *std::max_element(v.begin(), v.end())) << "</td></tr>\n";
  }
  html << "</tbody></table>\n<div class=\"legend\">";
  for (std::size_t k = 0; k < series.size(); ++k) {
    html << "<span><i style=\"background:" << (series[k] == "total" ? std::string("#222") : Hex(IndexColor(static_cast<int>(k) + 1)))
         << "\"></i>" << Escape(series[k]) << "</span>";
  }
  html << "</div>\n" << TimePlot(rows, series) << "\n";

  html << "<h2>Objects per frame</h2>\n" << ObjectsPlot(rows) << "\n";

  html << "<h2>Frames with failures or warnings</h2>\n";
  html << "<table id=\"problems\"><thead><tr><th>frame</th><th>source</th><th>kind</th><th>step</th><th>message</th>"
          "</tr></thead><tbody>\n";
  std::size_t problem_rows = 0;
  for (const auto& r : rows) {
    for (const auto& p : r.problems) {
      html << "<tr class=\"" << p.kind << "\"><td class=\"n\">" << r.frame << "</td><td>" << Escape(r.source) << "</td><td>"
           << p.kind << "</td><td>" << Escape(p.step) << "</td><td>" << Escape(p.message) << "</td></tr>\n";
      ++problem_rows;
    }
  }
  if (problem_rows == 0) html << "<tr><td colspan=\"5\">none</td></tr>\n";
  html << "</tbody></table>\n";

  if (!args.overlays.empty()) {
    // Every frame with a problem, then evenly spaced others: at most 120.
    constexpr std::size_t kMaxThumbnails = 120;
    std::vector<std::size_t> chosen;
    for (std::size_t i = 0; i < rows.size() && chosen.size() < kMaxThumbnails; ++i) {
      if (!rows[i].problems.empty()) chosen.push_back(i);
    }
    const std::size_t room = kMaxThumbnails - chosen.size();
    for (std::size_t k = 0; k < std::min(room, rows.size()); ++k) {
      const std::size_t i = k * rows.size() / std::min(room, rows.size());
      if (std::find(chosen.begin(), chosen.end(), i) == chosen.end()) chosen.push_back(i);
    }
    std::sort(chosen.begin(), chosen.end());
    html << "<h2>Overlays</h2>\n<div class=\"thumbs\" id=\"overlays\">\n";
    std::size_t shown = 0;
    for (std::size_t i : chosen) {
      const auto stem = std::filesystem::path(rows[i].source).stem().string();
      std::string uri = Thumbnail(std::filesystem::path(args.overlays) / (stem + ".png"));
      if (uri.empty()) uri = Thumbnail(std::filesystem::path(args.overlays) / (stem + ".jpg"));
      if (uri.empty()) continue;
      html << "<figure><img src=\"" << uri << "\" alt=\"frame " << rows[i].frame << "\" width=\"160\"/><figcaption>frame "
           << rows[i].frame << " · " << rows[i].objects << " objects" << (rows[i].problems.empty() ? "" : " ⚠")
           << "</figcaption></figure>\n";
      ++shown;
    }
    if (shown == 0) html << "<p>no overlay of these frames in " << Escape(args.overlays) << "</p>\n";
    html << "</div>\n";
  }
  html << "</body></html>\n";

  std::ofstream out(args.output);
  out << html.str();
  if (!out) throw IoError(args.output + ": cannot write the report");
  std::fprintf(stderr, "percas: report of %zu frames written to %s\n", rows.size(), args.output.c_str());
  return kExitOk;
}

}  // namespace percas::cli
