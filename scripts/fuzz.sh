#!/usr/bin/env bash
# Builds the reader fuzzers (clang, libFuzzer, ASan + UBSan) in build-fuzz/ and
# runs each on a copy of its seed corpus plus its committed regressions:
#   wlf_reader_fuzzer        .wlf files        fuzz/corpus/            fuzz/regressions/
#   npy_reader_fuzzer        .npy arrays       fuzz/corpus_npy/
#   capture_manifest_fuzzer  capture.yaml      fuzz/corpus_capture_manifest/  fuzz/regressions_capture_manifest/
#   calibration_yaml_fuzzer  calibration.yaml  fuzz/corpus_calibration_yaml/  fuzz/regressions_calibration_yaml/
#   pipeline_config_fuzzer   configs/*.yaml    fuzz/corpus_pipeline_config/   fuzz/regressions_pipeline_config/
#   positions_yaml_fuzzer    positions.yaml    fuzz/corpus_positions_yaml/    fuzz/regressions_positions_yaml/
#   resample_shard_fuzzer    resample.shard.yaml fuzz/corpus_resample_shard/  fuzz/regressions_resample_shard/
#   gantry_log_fuzzer        nfp import's CSV  fuzz/corpus_gantry_log/        fuzz/regressions_gantry_log/
#   response_csv_fuzzer      --response CSV    fuzz/corpus_response_csv/      fuzz/regressions_response_csv/
#   ies_reader_fuzzer        IES LM-63 files   fuzz/corpus_ies/               fuzz/regressions_luminaire_files/
#   ldt_reader_fuzzer        EULUMDAT files    fuzz/corpus_ldt/               fuzz/regressions_luminaire_files/
#   tm25_reader_fuzzer       TM-25 ray files   fuzz/corpus_tm25/              fuzz/regressions_tm25/
#   zemax_source_reader_fuzzer Zemax ray files fuzz/corpus_zemax_source/      fuzz/regressions_zemax_source/
#   viewer_request_fuzzer    nfp view queries  fuzz/corpus_viewer_request/
# Usage: scripts/fuzz.sh [seconds=60]   (NFP_FUZZ_JOBS=N: build with N jobs)
# `seconds` is the total: .wlf 30 %, .npy 20 %, IES and EULUMDAT 10 % each,
# TM-25 and Zemax 5 % each, the five YAML readers, the gantry log, the
# response curve and the viewer's request parser the rest in equal shares
# (each fuzzer at least 1 s).
# A crash leaves its input in build-fuzz/artifacts/; commit it to the
# fuzzer's regressions directory with the fix (the reader's own test replays
# them: codec_test's WlfRegressions, acquisition_capture_test's
# ManifestFuzz, GantryLogFuzz and ResponseCsvFuzz, calibration_test's CalibrationYamlFuzz,
# pipeline_test's ConfigFuzz, resample_test's ResampleShardFuzz, photometry_test's
# LuminaireFiles.Regressions, Tm25.Regressions and ZemaxSource.Regressions).
# fuzz/make_wlf_regressions.py writes the hand-made .wlf ones.
set -euo pipefail

seconds="${1:-60}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build-fuzz"

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DNFP_FUZZ=ON -DNFP_BUILD_TESTS=OFF -DNFP_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
ninja -C "$build" ${NFP_FUZZ_JOBS:+-j"$NFP_FUZZ_JOBS"} wlf_reader_fuzzer make_wlf_corpus npy_reader_fuzzer \
  capture_manifest_fuzzer calibration_yaml_fuzzer pipeline_config_fuzzer positions_yaml_fuzzer resample_shard_fuzzer \
  ies_reader_fuzzer ldt_reader_fuzzer tm25_reader_fuzzer zemax_source_reader_fuzzer viewer_request_fuzzer \
  gantry_log_fuzzer response_csv_fuzzer

share() {  # share PERCENT: that part of $seconds, at least 1
  local s=$(( seconds * $1 / 100 ))
  echo $(( s < 1 ? 1 : s ))
}
wlf_s="$(share 30)"
npy_s="$(share 20)"
luminaire_s="$(share 10)"
tm25_s="$(share 5)"
yaml_s=$(( (seconds - wlf_s - npy_s - 2 * luminaire_s - 2 * tm25_s) / 8 ))
(( yaml_s < 1 )) && yaml_s=1

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/wlf" "$work/npy" "$build/artifacts"
if compgen -G "$root/fuzz/corpus/*.wlf" >/dev/null; then
  cp "$root"/fuzz/corpus/*.wlf "$work/wlf"/
else
  "$build/fuzz/make_wlf_corpus" "$work/wlf"
fi

# -rss_limit_mb: the readers' caps bound allocations by a multiple of the
# input size; 2 GiB (the default) stays as the alarm for one that does not.
common=(-rss_limit_mb=2048 -timeout=10 -print_final_stats=1 -artifact_prefix="$build/artifacts/")

echo "== fuzz wlf_reader ($wlf_s s)"
"$build/fuzz/wlf_reader_fuzzer" -max_total_time="$wlf_s" -max_len=16384 "${common[@]}" \
  "$work/wlf" "$root/fuzz/regressions"

cp "$root"/fuzz/corpus_npy/*.npy "$work/npy"/
echo "== fuzz npy_reader ($npy_s s)"
"$build/fuzz/npy_reader_fuzzer" -max_total_time="$npy_s" -max_len=4096 "${common[@]}" "$work/npy"

# The YAML readers: text up to 16 KiB (the seeds are 1 to 9 KiB), with a
# dictionary of the keys and values the readers know (fuzz/yaml.dict).
# The harnesses that read paths make their files under TMPDIR: here, so that
# the trap removes them (libFuzzer's timed exit skips the harness's cleanup).
mkdir -p "$work/tmp"
for name in capture_manifest calibration_yaml pipeline_config positions_yaml resample_shard; do
  mkdir -p "$work/$name"
  cp "$root/fuzz/corpus_$name"/* "$work/$name"/
  echo "== fuzz $name ($yaml_s s)"
  TMPDIR="$work/tmp" "$build/fuzz/${name}_fuzzer" -max_total_time="$yaml_s" -max_len=16384 -dict="$root/fuzz/yaml.dict" \
    "${common[@]}" "$work/$name" "$root/fuzz/regressions_$name"
done

# The luminaire-file readers: text up to 16 KiB (the seeds are 2 to 12 KiB).
mkdir -p "$root/fuzz/regressions_luminaire_files"
for kind in ies ldt; do
  mkdir -p "$work/$kind"
  cp "$root/fuzz/corpus_$kind"/* "$work/$kind"/
  echo "== fuzz ${kind}_reader ($luminaire_s s)"
  "$build/fuzz/${kind}_reader_fuzzer" -max_total_time="$luminaire_s" -max_len=16384 "${common[@]}" \
    "$work/$kind" "$root/fuzz/regressions_luminaire_files"
done

# The TM-25 reader: the seeds are 36 KiB headers with a few rays (and one
# with a spectral table and an additional column), so inputs up to 40 KiB.
mkdir -p "$work/tm25"
cp "$root"/fuzz/corpus_tm25/* "$work/tm25"/
echo "== fuzz tm25_reader ($tm25_s s)"
"$build/fuzz/tm25_reader_fuzzer" -max_total_time="$tm25_s" -max_len=40960 "${common[@]}" \
  "$work/tm25" "$root/fuzz/regressions_tm25"
# The Zemax source-file reader: 208-byte headers with a few rays.
mkdir -p "$work/zemax"
cp "$root"/fuzz/corpus_zemax_source/* "$work/zemax"/
echo "== fuzz zemax_source_reader ($tm25_s s)"
"$build/fuzz/zemax_source_reader_fuzzer" -max_total_time="$tm25_s" -max_len=4096 "${common[@]}" \
  "$work/zemax" "$root/fuzz/regressions_zemax_source"

# nfp view's request parser: query text up to 4 KiB.
mkdir -p "$work/viewer_request"
cp "$root"/fuzz/corpus_viewer_request/* "$work/viewer_request"/
echo "== fuzz viewer_request ($yaml_s s)"
"$build/fuzz/viewer_request_fuzzer" -max_total_time="$yaml_s" -max_len=4096 "${common[@]}" "$work/viewer_request"

# nfp import's CSV gantry log: text up to 16 KiB.
mkdir -p "$work/gantry_log"
cp "$root"/fuzz/corpus_gantry_log/* "$work/gantry_log"/
echo "== fuzz gantry_log ($yaml_s s)"
"$build/fuzz/gantry_log_fuzzer" -max_total_time="$yaml_s" -max_len=16384 "${common[@]}" "$work/gantry_log" \
  "$root/fuzz/regressions_gantry_log"

# nfp import --response's CSV response curve: text up to 16 KiB.
mkdir -p "$work/response_csv"
cp "$root"/fuzz/corpus_response_csv/* "$work/response_csv"/
echo "== fuzz response_csv ($yaml_s s)"
"$build/fuzz/response_csv_fuzzer" -max_total_time="$yaml_s" -max_len=16384 "${common[@]}" "$work/response_csv" \
  "$root/fuzz/regressions_response_csv"
