#pragma once
namespace meshpost {
inline constexpr const char* kVersion = "0.1.0";
}
