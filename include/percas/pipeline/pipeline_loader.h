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

// The views a source type provides before any step runs.
std::vector<View> SourceViews(const std::string& source_type);

}  // namespace percas
