// The bundled slicer program (tests/data/slicer/disc.gcode, described in its README), as text.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace quell::testing {

inline std::string slicer_file() {
  std::ifstream in(std::string(QUELL_TEST_DATA_DIR) + "/slicer/disc.gcode");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace quell::testing
