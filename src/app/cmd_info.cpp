// bendray info: versions, Embree/TBB configuration, Vulkan devices.
#include "app/commands.h"
#include "core/error.h"
#include "vulkan/context.h"

#include <OpenImageIO/oiioversion.h>
#include <embree3/rtcore.h>
#include <oneapi/tbb/version.h>
#include <tbb/info.h>

#include <cstdio>
#include <thread>

namespace bendray {

namespace {
int run() {
  std::printf("bendray %s\n", BENDRAY_VERSION);
  RTCDevice dev = rtcNewDevice(nullptr);
  if (dev) {
    std::printf(
        "Embree %s (native packets: ray4 %s, ray8 %s, ray16 %s; stream %s)\n", RTC_VERSION_STRING,
        rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED) ? "yes" : "no",
        rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) ? "yes" : "no",
        rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) ? "yes" : "no",
        rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_RAY_STREAM_SUPPORTED) ? "yes" : "no");
    rtcReleaseDevice(dev);
  }
  std::printf("oneTBB %s, %d worker threads by default (%u hardware threads)\n", TBB_VERSION_STRING,
              tbb::info::default_concurrency(), std::thread::hardware_concurrency());
  std::printf("OpenImageIO %s\n", OIIO_VERSION_STRING);
  const auto devices = vk::listDevices();
  if (devices.empty()) std::printf("Vulkan: no device (no loader or driver): use --backend cpu\n");
  for (const vk::DeviceInfo& d : devices)
    std::printf("Vulkan device %d: %s (%s), Vulkan %u.%u, shaderFloat64 %s, shaderInt64 %s%s\n",
                d.index, d.name.c_str(), vk::deviceKindName(d.kind),
                VK_API_VERSION_MAJOR(d.apiVersion), VK_API_VERSION_MINOR(d.apiVersion),
                d.float64 ? "yes" : "no", d.int64 ? "yes" : "no",
                d.suitable ? "" : " (not usable)");
  return kExitSuccess;
}
}  // namespace

CommandSpec registerInfo(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("info", "Versions, Embree/TBB configuration, Vulkan devices");
  return {sub, &run};
}

}  // namespace bendray
