// The legs observer's pipeline: each rod's axis line from the two limb edges of its
// cylinder image (eq. 6-7 of Renaud et al. 2004), stage by stage: the rods predicted from
// the nominal geometry and the approximate camera pose (visibility.hpp, limbs.hpp), edges
// searched along the predicted limbs (edge_search.hpp) and fitted as lines (line_fit.hpp),
// both limbs refined by the profile fit (strip.hpp, profile_fit.hpp), the axis and its
// covariance (axis.hpp), the overlay (overlay.hpp).
#pragma once

#include <opencv2/core.hpp>

#include "pmcal/core/observations.hpp"
#include "pmcal/vision/observer.hpp"

namespace pmcal::legs {

/// The range of the measured axis (from the apparent width and the known radius) may
/// differ from the predicted one by this fraction; more, and the two limbs found are not
/// this rod's (typically one belongs to a rod beside it in the image).
constexpr double kMaxRangeError = 0.1;
constexpr double kMinSpanPx = 20.0;         ///< the inliers of a limb must span this much
constexpr double kSampleSpacingPx = 4.0;    ///< between edge samples along a limb

/// Observer::observe of the legs observer: adds the rods measured in `grey` to `sample`,
/// reports the others and why. Needs context.model and context.setup (else InputError).
ObserverReport observe_legs(const ObserverContext& context, const cv::Mat& grey, Sample& sample,
                            cv::Mat* overlay);

}  // namespace pmcal::legs
