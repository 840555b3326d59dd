#!/usr/bin/env bash
# Seeds the libFuzzer corpora from the repository's own files: each seed is copied into <corpus>/<target>/ only when
# that corpus has no file of its name yet, so a grown (or minimised) corpus is kept and new seeds are still added.
#   tests/fuzz/seed_corpus.sh <repository root> <corpus root>        (scripts/fuzz.sh runs it)
# Seeds of the text targets are cut to fit their -max_len (scripts/fuzz.sh): the first lines of the big files.
#   frames_reader_fuzz  tests/data/*.frames.jsonl; the first line and the first 8 lines of recordings/*.frames.jsonl
#   pipeline_file_fuzz  scenes/pipelines/*.yaml, tests/data/*.yaml
#   csv_trace_fuzz      every *.csv of the repository (recordings/), first 50 lines
#   calibration_fuzz    every *calib*.json of the repository, and tests/fuzz/seeds/calibration_fuzz/ (LeRobot's
#                       layout; the repository holds no calibration file of its own)
#   calibration_text_fuzz  tests/fuzz/seeds/calibration_text_fuzz/ (Isaac Teleop's plain text, hand-made; the
#                       repository holds no other .calib file)
#   xr_record_fuzz      tests/fuzz/seeds/xr_record_fuzz/: one small record of each XR type (and inactive ones), written
#                       by the real encoder and checked to decode by xr_mcap_tests (XrCodecTest.TheFuzzSeeds...),
#                       which also writes them again: TB_WRITE_XR_FUZZ_SEEDS=1 .../xr_mcap_tests --gtest_filter=*FuzzSeeds*
#   every target        tests/fuzz/seeds/<target>/: hand-made seeds and the inputs of fixed findings
# The other binary targets (feetech_parser_fuzz, mcap_reader_fuzz) start from an empty corpus.
set -euo pipefail
root="$1"
corpus="$2"

# seed TARGET NAME COMMAND...: the output of COMMAND becomes <corpus>/TARGET/NAME unless that file exists.
seed() {
  local target=$1 name=$2
  shift 2
  mkdir -p "$corpus/$target"
  local file="$corpus/$target/seed-$name"
  if [ ! -e "$file" ]; then "$@" >"$file"; fi
}

# The repository's files matching a name pattern, outside build directories and .git.
repo_files() {
  find "$root" \( -name 'build*' -o -name .git \) -prune -o -type f -name "$1" -print | sort
}

shopt -s nullglob
for f in "$root"/tests/data/*.frames.jsonl; do seed frames_reader_fuzz "$(basename "$f")" cat "$f"; done
for f in "$root"/recordings/*.frames.jsonl; do
  seed frames_reader_fuzz "$(basename "$f" .frames.jsonl).line1.frames.jsonl" head -n 1 "$f"
  seed frames_reader_fuzz "$(basename "$f" .frames.jsonl).head8.frames.jsonl" head -n 8 "$f"
done
for f in "$root"/scenes/pipelines/*.yaml "$root"/tests/data/*.yaml; do
  seed pipeline_file_fuzz "$(basename "$f")" cat "$f"
done
while IFS= read -r f; do seed csv_trace_fuzz "$(basename "$f")" head -n 50 "$f"; done < <(repo_files '*.csv')
while IFS= read -r f; do seed calibration_fuzz "$(basename "$f")" cat "$f"; done < <(repo_files '*calib*.json')
# Hand-made seeds, and the inputs of fixed findings (regressions every run tries again): tests/fuzz/seeds/<target>/.
for f in "$root"/tests/fuzz/seeds/*/*; do seed "$(basename "$(dirname "$f")")" "$(basename "$f")" cat "$f"; done
