#pragma once
// Flag values of the two executables: comma-separated numbers and the ROS 2 domain id, with errors that name
// the flag and the bad value.
#include <array>
#include <string>
#include <vector>

namespace hjarl::bridge {

// "0.5,-0.2,1.57" -> numbers; throws std::invalid_argument("<flag> <text>: expected N comma-separated numbers")
// when the count differs or an entry is not a finite number.
std::vector<double> parse_numbers(const std::string& flag, const std::string& text, std::size_t count);

// --domain when given (>= 0), else ROS_DOMAIN_ID, else 0; throws naming the flag or the variable when the
// value is not an integer in 0..232.
int resolve_domain_id(int flag_value);

// The start states of a protocol file (configs/bridge/seven_games.csv): lines "game,xA,yA,thA,xD,yD,thD",
// '#' comments and blank lines ignored, games numbered 1, 2, ... in order. Throws std::runtime_error naming
// the file and line of a malformed row.
std::vector<std::array<double, 6>> load_start_states(const std::string& path);

}  // namespace hjarl::bridge
