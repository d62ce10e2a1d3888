// Image files as pmcal reads them: whole, checked before decoding. A missing, empty,
// oversized, truncated or undecodable file is an InputError naming it, never an empty
// image that a detector would report as "no board found".
#pragma once

#include <cstdint>
#include <filesystem>

#include <opencv2/core.hpp>

namespace pmcal {

struct ImageLimits {
  static constexpr std::uintmax_t kMaxFileBytes = 256ull << 20;  ///< 256 MiB
  static constexpr std::int64_t kMaxPixels = 100'000'000;        ///< e.g. 10000 x 10000
};

/// Reads an image as 8-bit grey. A JPEG must hold its end-of-image marker (FF D9) after
/// its image data and a PNG end with its IEND chunk (a truncated file otherwise decodes as a partly grey
/// image, with only a warning from the decoder); the pixel count of either, read from
/// its header, must be within ImageLimits before any decoding.
cv::Mat read_grey_image(const std::filesystem::path& file);

}  // namespace pmcal
