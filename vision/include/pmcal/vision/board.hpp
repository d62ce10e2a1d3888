// Calibration boards: a chessboard or a ChArUco board, as a spec string, its
// corner positions in the board frame T, a printable image, and its detection.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "pmcal/vision/camera.hpp"

namespace pmcal {

/// chessboard:COLSxROWS:SQUARE          COLS x ROWS inner corners, square side in m
/// charuco:COLSxROWS:SQUARE:MARKER[:DICT] COLS x ROWS squares, marker side in m,
///                                       dictionary name as OpenCV's (default DICT_4X4_50)
struct BoardSpec {
  enum class Type { kChessboard, kCharuco };
  Type type = Type::kChessboard;
  int cols = 0;
  int rows = 0;
  double square = 0.0;
  double marker = 0.0;
  std::string dictionary = "DICT_4X4_50";

  std::string text() const;  ///< the spec string back
  /// Board frame T: origin at the first inner corner, x along a row of corners,
  /// y down the columns, z = x cross y (into the board, away from its printed face).
  /// Inner corner positions p_T in detection id order (chessboard: row-major).
  std::vector<Eigen::Vector3d> corners() const;
  /// Outer size of the printed board, m, and the position of its top-left edge in T.
  Eigen::Vector2d size() const;
  Eigen::Vector2d top_left_T() const;
};

/// Parses a spec string; InputError naming the string and what is wrong.
BoardSpec parse_board_spec(std::string_view spec);

/// The printed board as an 8-bit grey image at `pixels_per_metre`, white margin
/// of one square included in size(); pixel (0, 0)'s centre is at top_left_T() + 0.5 px.
cv::Mat board_image(const BoardSpec& spec, double pixels_per_metre);

/// Detected inner corners: ids index BoardSpec::corners(), pixels sub-pixel refined.
/// Corners found but not trusted are dropped and counted: in glare (saturated pixels in
/// their refinement window) or in deep shadow (too little contrast there).
struct BoardDetection {
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> pixels;
  int dropped_glare = 0;
  int dropped_shadow = 0;
};

/// Whether a detected chessboard grid (row-major, cols x rows pixels) is smooth: along every
/// row and column, each corner within max(2 px, 15 % of the local spacing) of the midpoint of
/// its two neighbours (perspective and lens distortion bend a grid far less). A corner
/// put on the wrong square breaks it.
bool chessboard_grid_is_smooth(const std::vector<Eigen::Vector2d>& pixels, int cols, int rows);

/// Finds the board in an 8-bit grey image; where uneven light defeats the search, again in
/// a copy with its local contrast normalised. nullopt when it is not found, or only
/// partly for a chessboard (before dropping corners in glare or shadow), or when `time_budget_s` (CPU seconds of the calling
/// thread) runs out (a fast pre-check
/// rejects images without a board first).
std::optional<BoardDetection> detect_board(const cv::Mat& grey, const BoardSpec& spec,
                                           double time_budget_s = 0.5);

/// Finds the board near its predicted pose X_CT (say from the nominal model and an
/// approximate camera pose), in a window around its predicted image: a chessboard by
/// matching that image (a shift of up to about a square) and refining each predicted
/// corner, all of which must show the four squares the board has there; a ChArUco board
/// by the marker search in the window. A few times faster than detect_board(); nullopt
/// when the board is not found there, or only partly for a chessboard.
std::optional<BoardDetection> detect_board_near(const cv::Mat& grey, const BoardSpec& spec,
                                                const CameraModel& camera,
                                                const Eigen::Isometry3d& X_CT_predicted,
                                                double time_budget_s = 0.5);

}  // namespace pmcal
