// A URDF or SRDF is given as a path or as its XML text (not installed): how the robot library
// tells the two apart, in one place for Robot and CollisionModel.
#pragma once

#include <algorithm>
#include <cctype>
#include <fstream>
#include <string>

namespace smoothstack::detail {

/// Text whose first non-blank character is '<' is XML, anything else a path.
inline bool looksLikeXml(const std::string& s) {
  const auto it =
      std::find_if(s.begin(), s.end(), [](unsigned char c) { return !std::isspace(c); });
  return it != s.end() && *it == '<';
}

/// Whether a file can be opened for reading.
inline bool fileExists(const std::string& path) {
  std::ifstream f(path);
  return f.good();
}

}  // namespace smoothstack::detail
