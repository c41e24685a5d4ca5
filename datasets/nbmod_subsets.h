#pragma once
// NBMOD's subset folders, as the authors name them: SSS, NSS and MOS.
namespace ragrasp {

inline constexpr const char* kSingleSimpleFolder = "single-simple";
inline constexpr const char* kSingleComplexFolder = "single-complex";
inline constexpr const char* kMultiObjectFolder = "multi-object";

}  // namespace ragrasp
