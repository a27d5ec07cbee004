#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "percas/annotator/annotator_description.h"
#include "percas/pipeline/pipeline_config.h"
#include "percas/registry.h"

namespace percas {

// Reads and completely validates a pipeline descriptor before any frame is
// touched: unknown or missing keys, unknown annotators, parameters of the
// wrong type or out of range, duplicate step names, and reads that neither
// the source nor an earlier step provides. `overrides` are "STEP.PARAM=VALUE"
// strings (the CLI's --set), validated the same way. Throws ConfigError whose
// message starts with file:line:column and names the key.
// `path` may also name a shipped descriptor ("tabletop", ResolvePipeline).
// A descriptor may `extends:` another (relative to its own directory, or a
// shipped name) and then lists only the steps it changes, removes or adds.
PipelineConfig LoadPipeline(const std::string& path, const Registry& registry,
                            const std::vector<std::string>& overrides = {});
// Same, from text; `display_name` stands for the file in messages.
PipelineConfig ParsePipeline(std::string_view yaml_text, const std::string& display_name,
                             const Registry& registry,
                             const std::vector<std::string>& overrides = {});

// Converts a YAML mapping of parameters ("{min_depth: 0.5}") for one annotator,
// with the same checks as a pipeline step. `context` prefixes messages.
ParamValues ParseParams(const AnnotatorDescription& annotator, std::string_view yaml_text,
                        const std::string& context);

// The directory of the descriptors shipped with percas: $PERCAS_PIPELINE_DIR,
// else share/percas/pipelines of the installation libpercas was loaded
// from, else the source tree's pipelines/ (a build tree). The CMake package
// exports it as percas_PIPELINE_DIR.
std::string ShippedPipelineDir();
// A descriptor by path ("my/p.yaml", relative to `base_dir` first when
// given) or by the name of a shipped one ("tabletop" or "tabletop.yaml").
// Empty when there is none.
std::string ResolvePipeline(const std::string& name_or_path, const std::string& base_dir = "");

// The views a source type provides before any step runs.
std::vector<View> SourceViews(SourceKind source_type);

}  // namespace percas
