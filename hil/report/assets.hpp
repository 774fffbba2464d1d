// uPlot (the npm package at the version hil/report/uplot/package-lock.json pins; MIT, its
// licence is uplotLicense()), fetched with npm ci and embedded at build time by
// hil/report/embed.cmake.
#pragma once

#include <string_view>

namespace hil::report {

[[nodiscard]] std::string_view uplotJs() noexcept;       ///< uPlot.iife.min.js
[[nodiscard]] std::string_view uplotCss() noexcept;      ///< uPlot.min.css
[[nodiscard]] std::string_view uplotLicense() noexcept;  ///< its MIT licence text

}  // namespace hil::report
