#include "sim/loop/run_html.h"

#include <cstdint>
#include <sstream>
#include <vector>

#include "retarget/core/atomic_file.h"
#include "retarget/core/read_file.h"
#include "sim/loop/run_plots.h"

namespace tb::loop {
namespace {

// RFC 4648 base64, for the plots embedded as data: URIs.
std::string Base64(const std::vector<std::uint8_t>& bytes) {
  constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t a = bytes[i];
    const std::uint32_t b = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const std::uint32_t c = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t triple = (a << 16) | (b << 8) | c;
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(triple >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[triple & 63] : '=';
  }
  return out;
}

constexpr std::string_view kStyle = R"(
body { font-family: sans-serif; margin: 2em; max-width: 1100px; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
pre { background: #f4f4f4; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
table.run td { padding: 0.1em 1em 0.1em 0; }
img { max-width: 100%; border: 1px solid #ddd; margin-bottom: 1em; }
video { max-width: 100%; background: #000; }
)";

}  // namespace

std::string EscapeMarkup(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void WriteRunHtml(const std::filesystem::path& directory, const RunDescription& description, const ClosedLoop& loop,
                  const scoring::RunScores& scores, std::string_view report_json) {
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>teleopbench run</title>\n"
       << "<style>" << kStyle << "</style>\n</head>\n<body>\n<h1>teleopbench run</h1>\n<table class=\"run\">\n";
  for (const auto& [key, value] : description) {
    html << "<tr><td>" << EscapeMarkup(key) << "</td><td><code>" << EscapeMarkup(value) << "</code></td></tr>\n";
  }
  html << "<tr><td>duration</td><td>" << loop.config().duration_s << " s at " << loop.config().control_rate_hz
       << " Hz</td></tr>\n</table>\n";

  html << "<h2>Summary</h2>\n<pre id=\"summary\">" << EscapeMarkup(FormatSummary(loop, scores)) << "</pre>\n";

  const std::filesystem::path video = directory / "video.mp4";
  if (std::filesystem::exists(video)) {
    // The duration is written into the page once the browser has read the file, so a headless test can check it.
    html << "<h2>Video</h2>\n<video id=\"video\" controls muted src=\"video.mp4\"></video>\n"
         << "<p>duration: <span id=\"video-duration\">not loaded</span> s</p>\n"
         << "<script>\nconst video = document.getElementById('video');\n"
         << "video.addEventListener('loadedmetadata', () => {\n"
         << "  document.getElementById('video-duration').textContent = video.duration.toFixed(3);\n});\n"
         << "video.addEventListener('error', () => {\n"
         << "  document.getElementById('video-duration').textContent = 'error';\n});\n</script>\n";
  }

  bool plots_heading = false;
  for (const std::string_view name : kRunPlotFiles) {
    const std::filesystem::path plot = directory / name;
    if (!std::filesystem::exists(plot)) continue;
    if (!plots_heading) html << "<h2>Plots</h2>\n";
    plots_heading = true;
    html << "<img alt=\"" << EscapeMarkup(name) << "\" src=\"data:image/png;base64,"
         << Base64(ReadRegularFileBytes(plot, kMaxTraceFileBytes, "WriteRunHtml()", "plot")) << "\">\n";
  }

  html << "<h2>report.json</h2>\n<pre id=\"report\">"
       << EscapeMarkup(report_json)
       << "</pre>\n</body>\n</html>\n";
  WriteFileAtomically(directory / kRunHtmlFile, html.str(), "WriteRunHtml()");
}

}  // namespace tb::loop
