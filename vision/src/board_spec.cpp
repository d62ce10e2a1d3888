// Board specs: parsing, the corner geometry in the board frame T, and the printed
// board's image (its black squares and markers, exactly area-sampled).
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <opencv2/aruco/charuco.hpp>
#include <string>

#include "board_internal.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/vision/board.hpp"

namespace pmcal {

namespace {

struct DictionaryName {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
};

constexpr std::array<DictionaryName, 21> kDictionaries = {{
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
}};

const DictionaryName* find_dictionary(std::string_view name) {
  for (const DictionaryName& d : kDictionaries)
    if (name == d.name) return &d;
  return nullptr;
}

}  // namespace

namespace detail {

cv::Ptr<cv::aruco::CharucoBoard> charuco_board(const BoardSpec& spec) {
  const DictionaryName* d = find_dictionary(spec.dictionary);
  PMCAL_THROW_UNLESS(d, InputError, "board '{}': unknown dictionary '{}'", spec.text(),
                     spec.dictionary);
  return cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square),
                                         static_cast<float>(spec.marker),
                                         cv::aruco::getPredefinedDictionary(d->id));
}

}  // namespace detail

namespace {

using detail::charuco_board;

/// A positive finite number, the whole of `text`.
bool parse_positive(std::string_view text, double& value) {
  const std::string s(text);
  if (s.empty()) return false;
  char* end = nullptr;
  value = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(value) && value > 0.0;
}

bool parse_int(std::string_view text, int& value) {
  if (text.empty() || text.size() > 6) return false;
  value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  return true;
}

/// An axis-aligned rectangle of the board, in T, m.
struct Rect {
  double x0, y0, x1, y1;
};

/// The black areas of the printed board, in T.
std::vector<Rect> black_rects(const BoardSpec& spec) {
  std::vector<Rect> rects;
  const double s = spec.square;
  if (spec.type == BoardSpec::Type::kChessboard) {
    // (cols + 1) x (rows + 1) squares, the top-left one black; inner corner (0, 0) at T's origin.
    for (int b = 0; b <= spec.rows; ++b)
      for (int a = 0; a <= spec.cols; ++a)
        if ((a + b) % 2 == 0) rects.push_back({(a - 1) * s, (b - 1) * s, a * s, (b * s)});
    return rects;
  }
  // ChArUco: OpenCV's board frame has its origin at the board's top-left corner, y down;
  // T's origin is at its first chessboard corner (s, s).
  const auto board = charuco_board(spec);
  const cv::Point3f o = board->chessboardCorners[0];
  std::vector<char> has_marker(static_cast<size_t>(spec.cols * spec.rows), 0);
  for (size_t i = 0; i < board->objPoints.size(); ++i) {
    const std::vector<cv::Point3f>& c = board->objPoints[i];
    const cv::Point3f mid = (c[0] + c[2]) * 0.5f;
    const int a = static_cast<int>(std::floor(mid.x / s)),
              b = static_cast<int>(std::floor(mid.y / s));
    has_marker[static_cast<size_t>(b * spec.cols + a)] = 1;
    // The marker's cells: a black border of one cell around markerSize^2 bits (1 = white);
    // corner 0 is the marker image's top-left, 1 its top-right, 3 its bottom-left.
    const int m = board->dictionary->markerSize;
    const cv::Mat bits = cv::aruco::Dictionary::getBitsFromByteList(
        board->dictionary->bytesList.rowRange(board->ids[i], board->ids[i] + 1), m);
    const double cell = spec.marker / (m + 2);
    const double x0 = std::min({c[0].x, c[1].x, c[2].x}) - o.x;
    const double y0 = std::min({c[0].y, c[1].y, c[2].y}) - o.y;
    assert(c[1].x > c[0].x && c[3].y > c[0].y);  // OpenCV 4.6: the marker is upright in T
    for (int r = 0; r < m + 2; ++r)
      for (int q = 0; q < m + 2; ++q) {
        const bool border = r == 0 || q == 0 || r == m + 1 || q == m + 1;
        if (border || bits.at<unsigned char>(r - 1, q - 1) == 0)
          rects.push_back({x0 + q * cell, y0 + r * cell, x0 + (q + 1) * cell, y0 + (r + 1) * cell});
      }
  }
  for (int b = 0; b < spec.rows; ++b)
    for (int a = 0; a < spec.cols; ++a)
      if (!has_marker[static_cast<size_t>(b * spec.cols + a)])
        rects.push_back({a * s - o.x, b * s - o.y, (a + 1) * s - o.x, (b + 1) * s - o.y});
  return rects;
}

}  // namespace

std::string BoardSpec::text() const {
  if (type == Type::kChessboard)
    return fmt::format("chessboard:{}x{}:{}", cols, rows, format_double(square));
  std::string s =
      fmt::format("charuco:{}x{}:{}:{}", cols, rows, format_double(square), format_double(marker));
  if (dictionary != "DICT_4X4_50") s += ":" + dictionary;
  return s;
}

std::vector<Eigen::Vector3d> BoardSpec::corners() const {
  const int nx = type == Type::kChessboard ? cols : cols - 1;
  const int ny = type == Type::kChessboard ? rows : rows - 1;
  std::vector<Eigen::Vector3d> p_T;
  p_T.reserve(static_cast<size_t>(std::max(0, nx * ny)));
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) p_T.emplace_back(c * square, r * square, 0.0);
  return p_T;
}

Eigen::Vector2d BoardSpec::size() const {
  // A white margin of one square around the squares.
  const int nx = type == Type::kChessboard ? cols + 1 : cols;
  const int ny = type == Type::kChessboard ? rows + 1 : rows;
  return {(nx + 2) * square, (ny + 2) * square};
}

Eigen::Vector2d BoardSpec::top_left_T() const { return {-2 * square, -2 * square}; }

// Bounds on a board spec (docs/formats.md, "Limits and refusals").
constexpr double kMinSquare = 1e-4;  // m
constexpr double kMaxSquare = 1.0;   // m
constexpr std::size_t kMaxSpecLength = 256;

BoardSpec parse_board_spec(std::string_view text) {
  PMCAL_THROW_UNLESS(text.size() <= kMaxSpecLength, InputError,
                     "board spec of {} characters; a spec has at most {}", text.size(),
                     kMaxSpecLength);
  const std::string s(text);
  std::vector<std::string_view> f;
  for (size_t start = 0;;) {
    const size_t colon = text.find(':', start);
    f.push_back(text.substr(
        start, colon == std::string_view::npos ? std::string_view::npos : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  BoardSpec spec;
  const char* usage =
      "expected chessboard:COLSxROWS:SQUARE or charuco:COLSxROWS:SQUARE:MARKER[:DICT]";
  if (f[0] == "chessboard") {
    spec.type = BoardSpec::Type::kChessboard;
    PMCAL_THROW_UNLESS(f.size() == 3, InputError, "board spec '{}': {}", s, usage);
  } else if (f[0] == "charuco") {
    spec.type = BoardSpec::Type::kCharuco;
    PMCAL_THROW_UNLESS(f.size() == 4 || f.size() == 5, InputError, "board spec '{}': {}", s, usage);
  } else {
    throw InputError(fmt::format("board spec '{}': unknown board type '{}'; {}", s, f[0], usage));
  }
  const size_t x = f[1].find('x');
  PMCAL_THROW_UNLESS(x != std::string_view::npos && parse_int(f[1].substr(0, x), spec.cols) &&
                         parse_int(f[1].substr(x + 1), spec.rows),
                     InputError, "board spec '{}': '{}' is not COLSxROWS", s, f[1]);
  const int least = spec.type == BoardSpec::Type::kChessboard ? 3 : 2;
  PMCAL_THROW_UNLESS(
      spec.cols >= least && spec.rows >= least && spec.cols <= 1000 && spec.rows <= 1000,
      InputError, "board spec '{}': {}x{} {}; at least {}x{}", s, spec.cols, spec.rows,
      spec.type == BoardSpec::Type::kChessboard ? "inner corners" : "squares", least, least);
  PMCAL_THROW_UNLESS(parse_positive(f[2], spec.square), InputError,
                     "board spec '{}': square side '{}' is not a positive number (m)", s, f[2]);
  PMCAL_THROW_UNLESS(spec.square >= kMinSquare && spec.square <= kMaxSquare, InputError,
                     "board spec '{}': square side {} m is outside [{}, {}] m", s, spec.square,
                     kMinSquare, kMaxSquare);
  if (spec.type == BoardSpec::Type::kCharuco) {
    PMCAL_THROW_UNLESS(parse_positive(f[3], spec.marker) && spec.marker < spec.square, InputError,
                       "board spec '{}': marker side '{}' is not a positive number (m) smaller "
                       "than the square",
                       s, f[3]);
    if (f.size() == 5) spec.dictionary = std::string(f[4]);
    const DictionaryName* d = find_dictionary(spec.dictionary);
    PMCAL_THROW_UNLESS(d, InputError, "board spec '{}': unknown dictionary '{}'", s,
                       spec.dictionary);
    const int markers = spec.cols * spec.rows / 2;
    const int available = cv::aruco::getPredefinedDictionary(d->id)->bytesList.rows;
    PMCAL_THROW_UNLESS(markers <= available, InputError,
                       "board spec '{}': {} markers needed, dictionary {} has {}", s, markers,
                       spec.dictionary, available);
  }
  return spec;
}

cv::Mat board_image(const BoardSpec& spec, double pixels_per_metre) {
  PMCAL_THROW_UNLESS(std::isfinite(pixels_per_metre) && pixels_per_metre > 0, InputError,
                     "board image: {} pixels per metre", pixels_per_metre);
  const Eigen::Vector2d size = spec.size() * pixels_per_metre;
  PMCAL_THROW_UNLESS(size.x() >= 4 && size.y() >= 4 && size.x() * size.y() < 4e8, InputError,
                     "board image of '{}': {:.0f} x {:.0f} pixels at {} px/m", spec.text(),
                     size.x(), size.y(), pixels_per_metre);
  const int w = static_cast<int>(std::lround(size.x())),
            h = static_cast<int>(std::lround(size.y()));
  // Exact area coverage of each black rectangle (anti-aliased, any scale).
  cv::Mat white(h, w, CV_32F, cv::Scalar(1.0f));
  const Eigen::Vector2d tl = spec.top_left_T();
  for (const Rect& r : black_rects(spec)) {
    const double u0 = (r.x0 - tl.x()) * pixels_per_metre, u1 = (r.x1 - tl.x()) * pixels_per_metre;
    const double v0 = (r.y0 - tl.y()) * pixels_per_metre, v1 = (r.y1 - tl.y()) * pixels_per_metre;
    const int i0 = std::max(0, static_cast<int>(std::floor(u0)));
    const int i1 = std::min(w, static_cast<int>(std::ceil(u1)));
    const int j0 = std::max(0, static_cast<int>(std::floor(v0)));
    const int j1 = std::min(h, static_cast<int>(std::ceil(v1)));
    for (int j = j0; j < j1; ++j) {
      const double oy = std::min(v1, j + 1.0) - std::max(v0, static_cast<double>(j));
      if (oy <= 0) continue;
      float* row = white.ptr<float>(j);
      for (int i = i0; i < i1; ++i) {
        const double ox = std::min(u1, i + 1.0) - std::max(u0, static_cast<double>(i));
        if (ox > 0) row[i] -= static_cast<float>(ox * oy);
      }
    }
  }
  cv::Mat image;
  white.convertTo(image, CV_8U, 255.0);
  return image;
}

}  // namespace pmcal
