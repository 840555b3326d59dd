#pragma once

// tb::scoring in one include: tracking-error metrics over time series. No MuJoCo: the closed loop feeds a Recorder,
// and the free functions score recordings offline.

#include "sim/scoring/cadence.h"       // IWYU pragma: export
#include "sim/scoring/error_stats.h"   // IWYU pragma: export
#include "sim/scoring/lag.h"           // IWYU pragma: export
#include "sim/scoring/pose_metrics.h"  // IWYU pragma: export
#include "sim/scoring/recorder.h"      // IWYU pragma: export
#include "sim/scoring/smoothness.h"    // IWYU pragma: export
#include "sim/scoring/time_series.h"   // IWYU pragma: export
