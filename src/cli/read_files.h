// SPDX-License-Identifier: Apache-2.0
// The files a run reads (each input, and the buffers and images a glTF input
// names beside it) and the files an output writes (a .gltf's .bin and images
// beside it), so that no output replaces a file that is read.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "cli/inputs.h"
#include "meshpost/format.h"
#include "meshpost/scene.h"

namespace meshpost::cli {

/// The external files a glTF input (.gltf, or .glb with external buffers) names:
/// its buffers' and images' relative URIs, percent-decoded, resolved beside it.
/// Empty for other files, data: URIs, and names its reader refuses (absolute,
/// "..", a scheme); empty too when the JSON cannot be read (the reader says why).
struct ExternalFile {
    std::string path;
    std::string uri;
    bool image = false;  ///< false: a buffer
};
std::vector<ExternalFile> gltf_external_files(const std::string& path);

/// Files by identity (device and inode: another spelling, a symbolic or a hard
/// link is the same file), each with what it is to this run.
class ReadFiles {
public:
    /// Adds every input (not "-") as `an_input` ("an input") and, for a glTF input
    /// (by its extension or --input-format, or of an unknown one), the files it names.
    static ReadFiles of(const std::vector<InputFile>& inputs, const std::string& input_format,
                        const std::string& an_input);

    /// Adds `path` (when it exists) as `what`, e.g. "an input".
    void add(const std::string& path, std::string what);

    /// What `path` is ("an input", "the buffer 'x.bin' of the input a.gltf"), or
    /// nullptr when it is none of the files (or does not exist).
    const std::string* find(const std::string& path) const;

    bool empty() const { return files_.empty(); }

private:
    std::map<std::pair<dev_t, ino_t>, std::string> files_;
};

/// The files an output named `output` in format `format` writes beside it, by
/// path: a .gltf's "<stem>.bin", and with `scene`, every name its writer may give
/// the images (gltf_writer.cpp image_file_name: io/gltf/gltf_uri.h prefixed_image_name,
/// else "<stem>_image<n>.<ext>"), a superset of those it writes. Empty for other formats.
std::vector<std::string> side_files(const std::string& output, Format format,
                                    const Scene* scene = nullptr);

/// The first of `files` that is one of `read` as "F, which the output O writes
/// beside it, is WHAT", or "" when none is.
std::string side_file_clash(const std::vector<std::string>& files, const std::string& output,
                            const ReadFiles& read);

}  // namespace meshpost::cli
