// The latency histogram picture (OpenCV stays in this file).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "bench/bench.hpp"

namespace pitseg::bench {

void write_latency_png(const std::filesystem::path& path, const std::vector<double>& ms, const std::string& title) {
  constexpr int kW = 900, kH = 480, kLeft = 70, kRight = 30, kTop = 50, kBottom = 60;
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  const LatencyStats s = latency_stats(ms);
  // Range: up to the p99 x 1.5 (the rest in the last bin), at least 10 ms.
  const double top = std::max(10.0, std::ceil(std::max(s.p99 * 1.5, s.p50 * 3.0)));
  constexpr int kBins = 60;
  std::vector<int> bins(kBins, 0);
  for (const double v : ms) {
    const int b = std::clamp(static_cast<int>(std::max(0.0, v) / top * kBins), 0, kBins - 1);
    ++bins[static_cast<std::size_t>(b)];
  }
  const int peak = std::max(1, *std::max_element(bins.begin(), bins.end()));
  const int pw = kW - kLeft - kRight, ph = kH - kTop - kBottom;
  const cv::Scalar ink(0, 0, 0), bar(200, 130, 40);
  for (int b = 0; b < kBins; ++b) {
    const int x0 = kLeft + b * pw / kBins, x1 = kLeft + (b + 1) * pw / kBins - 1;
    const int hgt = bins[static_cast<std::size_t>(b)] * ph / peak;
    if (hgt > 0) cv::rectangle(img, cv::Point(x0, kTop + ph - hgt), cv::Point(x1, kTop + ph), bar, cv::FILLED);
  }
  cv::line(img, cv::Point(kLeft, kTop + ph), cv::Point(kLeft + pw, kTop + ph), ink, 1);
  cv::line(img, cv::Point(kLeft, kTop), cv::Point(kLeft, kTop + ph), ink, 1);
  auto text = [&](const std::string& t, cv::Point p, double scale = 0.45) {
    cv::putText(img, t, p, cv::FONT_HERSHEY_SIMPLEX, scale, ink, 1, cv::LINE_AA);
  };
  for (int i = 0; i <= 5; ++i) {
    const double v = top * i / 5.0;
    const int x = kLeft + static_cast<int>(pw * i / 5.0);
    cv::line(img, cv::Point(x, kTop + ph), cv::Point(x, kTop + ph + 5), ink, 1);
    char b[32];
    std::snprintf(b, sizeof b, "%.0f", v);
    text(b, cv::Point(x - 8, kTop + ph + 20));
  }
  text("ms (last bin: everything beyond)", cv::Point(kLeft + pw / 2 - 110, kH - 15));
  char b[32];
  std::snprintf(b, sizeof b, "%d", peak);
  text(b, cv::Point(10, kTop + 5));
  text("0", cv::Point(40, kTop + ph));
  auto mark = [&](double v, const char* name, cv::Scalar c) {
    const int x = kLeft + static_cast<int>(std::min(v, top) / top * pw);
    cv::line(img, cv::Point(x, kTop), cv::Point(x, kTop + ph), c, 2, cv::LINE_AA);
    char l[48];
    std::snprintf(l, sizeof l, "%s %.1f", name, v);
    cv::putText(img, l, cv::Point(x + 4, kTop + 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, c, 1, cv::LINE_AA);
  };
  if (s.n > 0) {
    mark(s.p50, "p50", cv::Scalar(40, 160, 40));
    mark(s.p99, "p99", cv::Scalar(40, 40, 220));
  }
  char head[160];
  std::snprintf(head, sizeof head, "%s  (n %llu, p90 %.1f, max %.1f ms)", title.c_str(), static_cast<unsigned long long>(s.n),
                s.p90, s.max);
  text(head, cv::Point(kLeft, 30), 0.55);
  if (!cv::imwrite(path.string(), img)) throw std::runtime_error(path.string() + ": cannot write the PNG");
}

}  // namespace pitseg::bench
