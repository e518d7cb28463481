#pragma once
// An 8-bit RGB picture for the report, the few drawing operations its figures need, and PNG output through
// stb_image_write.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace shape {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel, row 0 at the top

  // A width×height image filled with `fill`. Throws shape::Error when a side is < 1.
  Image(int width, int height, Rgb fill);
  Image() = default;

  void set(int x, int y, Rgb c);  // ignores pixels outside the image
};

// A filled disc of `radius` pixels centred at (cx, cy), with a one-pixel `outline`.
void draw_disc(Image& img, double cx, double cy, double radius, Rgb fill, Rgb outline);

// Text (ASCII) with stb_easy_font's built-in font, top-left at (x, y), each font pixel drawn as
// `scale`×`scale` image pixels.
void draw_text(Image& img, int x, int y, const std::string& text, Rgb color, int scale = 1);

// Writes `img` as PNG, atomically (io/atomic_write.h). Throws shape::Error when encoding or writing fails.
void write_png(const std::filesystem::path& path, const Image& img);

// A colour for t in [0, 1] on a red → yellow → green ramp (values outside are clamped).
Rgb ramp_color(double t);

}  // namespace shape
