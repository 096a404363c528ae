// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// OpenColorIO configs and CPU processors, built once and shared: both are immutable and
// thread-safe, and building a processor costs far more than applying it to a row.
#include <idmatte/color.h>
#include <idmatte/error.h>

#include "ocio_cache_pvt.h"
#include "transform_pvt.h"

#include <map>
#include <mutex>

namespace idmatte::nodes {

namespace {

OCIO::ConstConfigRcPtr config_for(const std::string& path)
{
    static std::mutex mutex;
    static std::map<std::string, OCIO::ConstConfigRcPtr> configs;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = configs.find(path);
    if (it != configs.end())
        return it->second;
    try {
        return configs[path] = OCIO::Config::CreateFromFile(path.c_str());
    } catch (const OCIO::Exception& e) {
        throw Error(path, std::string("cannot load the OCIO config: ") + e.what());
    }
}

}  // namespace

OCIO::ConstCPUProcessorRcPtr processor_for(const Value& transform, const std::string& config)
{
    const std::string path = config.empty() ? default_ocio_config() : config;
    if (path.empty())
        throw Error(ErrorKind::Usage, "OCIO", "no OCIO config: set $OCIO, or install idmatte with its shipped config");
    const std::string key = path + "\n" + transform.dump();
    static std::mutex mutex;
    static std::map<std::string, OCIO::ConstCPUProcessorRcPtr> processors;
    {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = processors.find(key);
        if (it != processors.end())
            return it->second;
    }
    OCIO::ConstConfigRcPtr cfg = config_for(path);
    OCIO::ConstCPUProcessorRcPtr cpu;
    try {
        cpu = cfg->getProcessor(make_transform(transform, cfg))->getDefaultCPUProcessor();
    } catch (const OCIO::Exception& e) {
        throw Error(ErrorKind::Usage, "OCIO", transform.dump() + ": " + e.what());
    }
    std::lock_guard<std::mutex> lock(mutex);
    // A slider drag makes a new transform per step: keep the cache bounded.
    if (processors.size() >= 64)
        processors.clear();
    processors[key] = cpu;
    return cpu;
}

}  // namespace idmatte::nodes
