// Internal to the pipeline: the two paths behind run_alignment.
#pragma once

#include "mamm/pipeline/run_alignment.hpp"

namespace mamm::pipeline {

/// run_alignment under the dense schedules (fast or exact, as options.align.schedule says, with
/// Library run as Fast): the whole of `original`.
Outcome run_dense_alignment(const PreparedOriginal& original, const PreparedControl& control,
                            const RunOptions& options, const align::Constraints& constraints,
                            const align::ProgressCallback& progress, const align::WarmStart* warm,
                            const align::QualityReference* quality_ref);

/// run_alignment under the library schedule (library_schedule.hpp): select, align the
/// sub-library densely, map the provenance back. `warm_asked`: a warm start was offered (it is
/// not used: result.warm_message says so).
Outcome run_library_schedule(const PreparedOriginal& original, const PreparedControl& control,
                             const RunOptions& options, const align::Constraints& constraints,
                             const align::ProgressCallback& progress, bool warm_asked);

}  // namespace mamm::pipeline
