#!/usr/bin/env bash
# report.html in a real headless browser (Debian's chromium): a run with plots and video, the page loaded from its
# folder as a user would open the CI artifact. Checks: no console message at all (errors or otherwise), the video
# element read the MP4 with the duration the run implies, the four plots embedded; keeps a screenshot of the page as
# a test artefact in the build tree.
#
#   bash tests/render/report_html_test.sh <teleopbench binary> <source dir> <artefact dir>
set -euo pipefail

bin=$1
src=$2
artefacts=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() {
  echo "report_html: FAIL: $*" >&2
  exit 1
}
command -v chromium >/dev/null || fail "chromium is not installed (scripts/setup.sh installs it)"

cd "$src"
"$bin" run --duration 2 --plots --video --size 320x240 --out "$work/run" >/dev/null 2>"$work/run.err" ||
  fail "run exited with $?: $(cat "$work/run.err")"
[[ -f "$work/run/report.html" ]] || fail "no report.html: $(ls -A "$work/run")"

browse() {  # browse ARGS...: chromium headless on the page, its log on stderr
  timeout 120 chromium --headless=new --no-sandbox --disable-gpu --mute-audio --user-data-dir="$work/profile" \
    --virtual-time-budget=10000 --enable-logging=stderr --v=0 "$@" "file://$work/run/report.html"
}
browse --dump-dom >"$work/dom.html" 2>"$work/chromium.log" || fail "chromium exited with $?: $(tail -3 "$work/chromium.log")"
if grep -q ':CONSOLE' "$work/chromium.log"; then fail "the page logged: $(grep ':CONSOLE' "$work/chromium.log")"; fi
# 2 s at 100 Hz: ticks end at 2.01 s, so frames k / 30 s for k = 0 .. 60: 61 frames, 2.033 s of video.
duration=$(grep -o 'id="video-duration">[^<]*' "$work/dom.html" | sed 's/.*>//')
[[ $duration == 2.033 ]] || fail "the video element reports duration '$duration', expected 2.033"
[[ $(grep -o 'src="data:image/png;base64,' "$work/dom.html" | wc -l) -eq 4 ]] || fail "the page does not embed 4 plots"
grep -q 'id="summary"' "$work/dom.html" || fail "no summary table"

mkdir -p "$artefacts"
browse --screenshot="$artefacts/report_html.png" --window-size=1200,2400 2>/dev/null >/dev/null ||
  fail "chromium could not take a screenshot"
[[ -s "$artefacts/report_html.png" ]] || fail "no screenshot"
echo "report_html: OK (screenshot: $artefacts/report_html.png)"
