#pragma once
// Named conversion schedules, for the command line and the pipeline: "quick" (12 views, 32² then 64², 100
// steps, the 3D term's outer surface from 24 views at 256²: smoke runs and the tests), "default"
// (DeformOptions' defaults), "reference" (SoftRas's demo_deform, reference_deform_options), or explicit
// stages "RES:SIGMA:ITERS[,RES:SIGMA:ITERS...]" on the default options without their thin stages, restarts
// and clean descent (the list is the whole schedule; DeformOptions::thin_stages, thin_restarts,
// thin_polish_steps). symmetry false (`--no-symmetry`)
// turns symmetric conversion off and gives "default" and stage lists the non-symmetric default of 32 views
// (the symmetric default's 64 are 32 mirror pairs, rendering one of each), so that `--no-symmetry` converts
// as shapekit did before symmetric conversion.
// Throws shape::Error naming the text when it is none of these.
#include <string>

#include "libshape/deform/deform_to_template.h"

namespace shape {

DeformOptions deform_preset(const std::string& text, bool symmetry = true);

// A schedule rescaled (`shapekit deform --res/--iters`, `build`, Python): with final_resolution > 0 the last
// stage gets that resolution, earlier stages keep their ratio to it (at least 4 pixels) and each σ scales
// with the pixel area (σ / f², f the resolution factor); with total_iterations > 0 the stages' steps are
// set to that total, split in their original proportions (evenly when they were all 0; the last stage takes
// the rounding); the thin stages (DeformOptions::thin_stages) are rescaled alike, their steps in proportion
// to the schedule's total. 0 leaves either as it is. Throws shape::Error when either is negative or a rescaled
// resolution would exceed 4096.
DeformOptions rescale_schedule(const DeformOptions& options, int final_resolution, int total_iterations);

}  // namespace shape
