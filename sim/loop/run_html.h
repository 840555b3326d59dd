#pragma once

// report.html: one page per run that a browser opens offline from the run's folder (a CI artifact): the summary
// table, the plots (embedded, so the page stands alone), the video (video.mp4 beside it, in a <video> element),
// and report.json in full (configuration, stats, fault counts, scores).

#include <filesystem>
#include <string>
#include <string_view>

#include "sim/loop/closed_loop.h"
#include "sim/loop/run_report.h"
#include "sim/scoring/recorder.h"

namespace tb::loop {

inline constexpr std::string_view kRunHtmlFile = "report.html";

/// `text` with & < > " as entities: safe inside HTML and XML text and attribute values.
std::string EscapeMarkup(std::string_view text);

/// Writes DIR/report.html from the run, its report.json text (WriteRunOutputs) and the files already in
/// `directory` (the plots and video.mp4 when there). @throws std::exception naming the file on I/O failure.
void WriteRunHtml(const std::filesystem::path& directory, const RunDescription& description, const ClosedLoop& loop,
                  const scoring::RunScores& scores, std::string_view report_json);

}  // namespace tb::loop
