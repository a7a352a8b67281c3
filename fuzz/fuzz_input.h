// Helpers the fuzz targets share: a scratch folder for loaders that read files, and the section
// format that packs several files into one fuzz input.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace stereoloop::fuzz {

// A folder of this process under the system temp folder, emptied by each call (one input at a
// time), removed at exit.
std::filesystem::path FreshScratchFolder();
// Writes `bytes` to `folder`/`name` (creating parent folders).
std::filesystem::path WriteFile(const std::filesystem::path& folder, const std::string& name,
                                std::string_view bytes);

// Several named files in one input: each section starts with a line "--- NAME" and runs to the
// newline before the next such line. Bytes before the first header are ignored. JoinSections is
// the inverse for bodies that contain no "\n--- ".
using Section = std::pair<std::string, std::string>;
std::vector<Section> SplitSections(std::string_view input);
std::string JoinSections(const std::vector<Section>& sections);

// The first line of `input` and the rest ("set\nblockSize=9" -> {"set", "blockSize=9"}).
std::pair<std::string_view, std::string_view> SplitFirstLine(std::string_view input);

// A small textured grey image (w x h, 8-bit) encoded as PNG: seeds for image inputs.
std::string TexturePng(int width, int height, int seed);

}  // namespace stereoloop::fuzz
