#include "pmcal/vision/image_file.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

using Bytes = std::vector<unsigned char>;

bool starts_with(const Bytes& b, std::initializer_list<unsigned char> magic) {
  return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin());
}

std::uint32_t big_endian(const Bytes& b, std::size_t at, int bytes) {
  std::uint32_t v = 0;
  for (int k = 0; k < bytes; ++k) v = (v << 8) | b[at + static_cast<std::size_t>(k)];
  return v;
}

/// A JPEG's frame size and where its first scan starts, from walking its segments.
struct JpegLayout {
  std::optional<std::int64_t> pixels;  ///< width x height of the first frame header
  std::size_t scan = 0;                ///< offset of the first start-of-scan marker; 0 if none
};

JpegLayout jpeg_layout(const Bytes& b) {
  JpegLayout out;
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return out;
    const unsigned char marker = b[i + 1];
    if (marker == 0xFF) { ++i; continue; }  // fill byte
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) { i += 2; continue; }
    const std::size_t length = big_endian(b, i + 2, 2);
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                     marker != 0xCC;
    if (sof && !out.pixels && i + 9 <= b.size())
      out.pixels = std::int64_t{big_endian(b, i + 5, 2)} * std::int64_t{big_endian(b, i + 7, 2)};
    if (marker == 0xDA) { out.scan = i; return out; }
    if (length < 2) return out;
    i += 2 + length;
  }
  return out;
}

/// What is wrong with the bytes of a JPEG or PNG before decoding, or "" if nothing seen.
std::string check_container(const Bytes& b) {
  if (starts_with(b, {0xFF, 0xD8, 0xFF})) {
    // Inside the scan data a 0xFF byte is followed by 0x00 or a restart marker, so the
    // first FF D9 after the first scan is the image's end (a thumbnail's comes before);
    // bytes after it (some cameras append data) are allowed.
    const JpegLayout layout = jpeg_layout(b);
    if (!layout.pixels || layout.scan == 0)
      return "corrupt JPEG (no frame header and scan before the end of the file)";
    const std::array<unsigned char, 2> eoi = {0xFF, 0xD9};
    const auto scan = b.begin() + static_cast<std::ptrdiff_t>(layout.scan);
    if (std::search(scan, b.end(), eoi.begin(), eoi.end()) == b.end())
      return "truncated JPEG (no end-of-image marker FF D9 after its image data)";
    if (*layout.pixels > ImageLimits::kMaxPixels || *layout.pixels == 0)
      return fmt::format("a JPEG of {} pixels (at most {} are accepted)", *layout.pixels,
                         ImageLimits::kMaxPixels);
  } else if (starts_with(b, {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) {
    if (b.size() < 33 || big_endian(b, 12, 4) != big_endian({'I', 'H', 'D', 'R'}, 0, 4))
      return "corrupt PNG (no IHDR header)";
    const std::int64_t pixels = std::int64_t{big_endian(b, 16, 4)} * big_endian(b, 20, 4);
    if (pixels > ImageLimits::kMaxPixels || pixels == 0)
      return fmt::format("a PNG of {} x {} pixels (at most {} pixels are accepted)",
                         big_endian(b, 16, 4), big_endian(b, 20, 4), ImageLimits::kMaxPixels);
    const std::array<unsigned char, 8> iend = {'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    if (!std::equal(iend.begin(), iend.end(), b.end() - 8))
      return "truncated PNG (it does not end with the IEND chunk)";
  }
  return "";
}

}  // namespace

cv::Mat read_grey_image(const std::filesystem::path& file) {
  std::error_code ec;
  PMCAL_THROW_UNLESS(std::filesystem::is_regular_file(file, ec), InputError,
                     "image '{}' does not exist or is not a file", file.string());
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  PMCAL_THROW_UNLESS(!ec && size > 0, InputError, "image '{}' is an empty file", file.string());
  PMCAL_THROW_UNLESS(size <= ImageLimits::kMaxFileBytes, InputError,
                     "image '{}' is {} bytes; at most {} MiB are accepted", file.string(), size,
                     ImageLimits::kMaxFileBytes >> 20);
  Bytes bytes(size);
  std::ifstream in(file, std::ios::binary);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  PMCAL_THROW_UNLESS(in.gcount() == static_cast<std::streamsize>(size), InputError,
                     "cannot read image '{}'", file.string());
  const std::string problem = check_container(bytes);
  PMCAL_THROW_UNLESS(problem.empty(), InputError, "image '{}': {}", file.string(), problem);
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("cannot read image '{}': {}", file.string(), e.err));
  }
  PMCAL_THROW_UNLESS(!image.empty(), InputError,
                     "cannot read image '{}': not an image OpenCV can decode, or corrupt",
                     file.string());
  return image;
}

}  // namespace pmcal
