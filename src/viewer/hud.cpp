#include "viewer/hud.h"

#include "core/error.h"
#include "viewer/display.h"

#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>
#include <algorithm>

namespace bendray {

namespace {

void checkImgui(VkResult r) {
  if (r != VK_SUCCESS)
    throw RuntimeError(
        fmt::format("bendray view: the HUD's Vulkan call failed ({})", static_cast<int>(r)));
}

constexpr int kMinCompareHeight = 16, kMaxCompareHeight = 2160;

const char* const kFateNames[5] = {"escaped", "captured", "hit", "budget exhausted",
                                   "numerical failure"};

}  // namespace

HudInput::HudInput(GLFWwindow* window) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini beside the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForVulkan(window, true);
}

HudInput::~HudInput() {
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

HudRenderer::HudRenderer(vk::Context& context, VkFormat format, std::uint32_t imageCount)
    : context_(context), format_(format) {
  VkDevice device = context_.device();
  VkAttachmentDescription colour{};
  colour.format = format;
  colour.samples = VK_SAMPLE_COUNT_1_BIT;
  colour.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
  colour.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  colour.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  colour.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  colour.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  colour.finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkSubpassDescription sub{};
  sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  sub.colorAttachmentCount = 1;
  sub.pColorAttachments = &ref;
  VkRenderPassCreateInfo rp{};
  rp.sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO;
  rp.attachmentCount = 1;
  rp.pAttachments = &colour;
  rp.subpassCount = 1;
  rp.pSubpasses = &sub;
  context_.check(vkCreateRenderPass(device, &rp, nullptr, &pass_), "vkCreateRenderPass");
  VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16};
  VkDescriptorPoolCreateInfo dp{};
  dp.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  dp.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  dp.maxSets = 16;
  dp.poolSizeCount = 1;
  dp.pPoolSizes = &size;
  context_.check(vkCreateDescriptorPool(device, &dp, nullptr, &pool_), "vkCreateDescriptorPool");
  ImGui_ImplVulkan_InitInfo info{};
  info.Instance = context_.instance();
  info.PhysicalDevice = context_.physicalDevice();
  info.Device = device;
  info.QueueFamily = context_.queueFamily();
  info.Queue = context_.queue();
  info.DescriptorPool = pool_;
  info.MinImageCount = std::max<std::uint32_t>(imageCount, 2);
  info.ImageCount = std::max<std::uint32_t>(imageCount, 2);
  info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  info.CheckVkResultFn = checkImgui;
  if (!ImGui_ImplVulkan_Init(&info, pass_))
    throw RuntimeError("bendray view: the HUD cannot start");
  initialised_ = true;
  vk::CommandBuffer fonts = context_.beginCommands();
  ImGui_ImplVulkan_CreateFontsTexture(fonts.handle());
  context_.submitAndWait(std::move(fonts));
  ImGui_ImplVulkan_DestroyFontUploadObjects();
}

HudRenderer::~HudRenderer() {
  if (!context_.abandoned()) vkDeviceWaitIdle(context_.device());
  if (initialised_) ImGui_ImplVulkan_Shutdown();
  releaseImages();
  if (pool_) vkDestroyDescriptorPool(context_.device(), pool_, nullptr);
  if (pass_) vkDestroyRenderPass(context_.device(), pass_, nullptr);
}

void HudRenderer::releaseImages() {
  for (VkFramebuffer f : framebuffers_) vkDestroyFramebuffer(context_.device(), f, nullptr);
  for (VkImageView v : views_) vkDestroyImageView(context_.device(), v, nullptr);
  framebuffers_.clear();
  views_.clear();
}

void HudRenderer::setImages(const std::vector<VkImage>& images, VkExtent2D extent) {
  releaseImages();
  images_ = images;
  extent_ = extent;
  VkDevice device = context_.device();
  ImGui_ImplVulkan_SetMinImageCount(
      std::max<std::uint32_t>(static_cast<std::uint32_t>(images.size()), 2));
  for (VkImage image : images) {
    VkImageViewCreateInfo v{};
    v.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
    v.image = image;
    v.viewType = VK_IMAGE_VIEW_TYPE_2D;
    v.format = format_;
    v.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkImageView view = VK_NULL_HANDLE;
    context_.check(vkCreateImageView(device, &v, nullptr, &view), "vkCreateImageView");
    views_.push_back(view);
    VkFramebufferCreateInfo f{};
    f.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO;
    f.renderPass = pass_;
    f.attachmentCount = 1;
    f.pAttachments = &view;
    f.width = extent.width;
    f.height = extent.height;
    f.layers = 1;
    VkFramebuffer fb = VK_NULL_HANDLE;
    context_.check(vkCreateFramebuffer(device, &f, nullptr, &fb), "vkCreateFramebuffer");
    framebuffers_.push_back(fb);
  }
}

void HudRenderer::record(VkCommandBuffer cb, std::uint32_t index) {
  ImDrawData* draw = ImGui::GetDrawData();
  BENDRAY_CHECK(index < framebuffers_.size(), "a framebuffer for every swapchain image");
  VkImageMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  b.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  b.newLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  b.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = images_[index];
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, 0, 0, nullptr, 0, nullptr, 1,
                       &b);
  VkRenderPassBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO;
  begin.renderPass = pass_;
  begin.framebuffer = framebuffers_[index];
  begin.renderArea.extent = extent_;
  vkCmdBeginRenderPass(cb, &begin, VK_SUBPASS_CONTENTS_INLINE);
  if (draw) ImGui_ImplVulkan_RenderDrawData(draw, cb);
  vkCmdEndRenderPass(cb);
}

HudLayout buildHud(const HudStatus& s, std::vector<int>& actions, int& compareHeight) {
  // Never larger than the window, less a margin on each side: past that the panel scrolls
  // (a 480-row window holds the frame's numbers and the error; the rest scrolls or folds).
  constexpr float kMargin = 8;
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  const ImVec2 most(std::max(display.x - 2 * kMargin, 32.f),
                    std::max(display.y - 2 * kMargin, 32.f));
  ImGui::SetNextWindowPos(ImVec2(kMargin, kMargin), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSizeConstraints(ImVec2(0, 0), most);
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::Begin("bendray view", nullptr,
               ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_HorizontalScrollbar);
  ImGui::Text("%.1f ms (%.0f fps), GPU %.1f ms", s.frameMs,
              s.frameMs > 0 ? 1000.0 / s.frameMs : 0.0, s.gpuMs);
  ImGui::Text("%dx%d of %dx%d, %d/%d samples", s.renderWidth, s.renderHeight, s.windowWidth,
              s.windowHeight, s.traced, s.target);
  ImGui::Text("%.0f steps per pixel and sample", s.stepsPerPixel);
  for (int f = 0; f < 5; ++f) {
    if (s.fates[static_cast<std::size_t>(f)] == 0) continue;
    const auto c = fateColour(f);
    ImGui::ColorButton(kFateNames[f], ImVec4(c[0] / 255.f, c[1] / 255.f, c[2] / 255.f, 1.f),
                       ImGuiColorEditFlags_NoTooltip, ImVec2(10, 10));
    ImGui::SameLine();
    ImGui::Text("%s %lld", kFateNames[f],
                static_cast<long long>(s.fates[static_cast<std::size_t>(f)]));
  }
  ImGui::Text("%s", s.device.c_str());
  if (!s.error.empty()) {  // near the top, so that a short window shows it unscrolled
    ImGui::Separator();
    ImGui::PushTextWrapPos(std::min(480.f, most.x - 2 * kMargin));
    ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "%s", s.error.c_str());
    ImGui::PopTextWrapPos();
  }
  HudLayout layout;
  const auto button = [&](const char* label, int key) {
    if (ImGui::Button(label)) actions.push_back(key);
    if (ImGui::IsItemVisible()) {
      const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
      layout.buttons.push_back({key, a.x, a.y, b.x, b.y});
    }
  };
  // The sections fold (a click on the header), each open at first.
  const auto section = [](const char* label) {
    return ImGui::CollapsingHeader(label, ImGuiTreeNodeFlags_DefaultOpen);
  };
  if (section("switches")) {
    ImGui::Text("model %s, %s", s.model.c_str(), s.integrator.c_str());
    button("model (M)", GLFW_KEY_M);
    ImGui::SameLine();
    button("integrator (I)", GLFW_KEY_I);
    ImGui::Text("%s, %s, accuracy %g px", s.mode.c_str(), s.precision.c_str(), s.accuracy);
    button("adaptive/uniform (U)", GLFW_KEY_U);
    ImGui::SameLine();
    button("fp32/fp64 (F)", GLFW_KEY_F);
    button("accuracy / 2 ([)", GLFW_KEY_LEFT_BRACKET);
    ImGui::SameLine();
    button("accuracy x 2 (])", GLFW_KEY_RIGHT_BRACKET);
    ImGui::Text("samples when still: %d", s.accumulate);
    button("samples / 2 (-)", GLFW_KEY_MINUS);
    ImGui::SameLine();
    button("samples x 2 (+)", GLFW_KEY_EQUAL);
  }
  if (section("overlay")) {
    ImGui::Text("overlay: %s", s.overlay.c_str());
    button("colour (1)", GLFW_KEY_1);
    ImGui::SameLine();
    button("fates (2)", GLFW_KEY_2);
    ImGui::SameLine();
    button("steps (3)", GLFW_KEY_3);
  }
  if (section("camera")) {
    if (s.orbit >= 0) ImGui::Text("orbit around mass %d of %d", s.orbit, s.masses);
    else ImGui::Text("free flight");
    button(s.masses > 0 ? "orbit next mass (Tab)" : "orbit (no masses)", GLFW_KEY_TAB);
    button("screenshot (P)", GLFW_KEY_P);
    ImGui::SameLine();
    button("copy camera (C)", GLFW_KEY_C);
    ImGui::SameLine();
    button(s.recording ? "stop and save flight (R)" : "record flight (R)", GLFW_KEY_R);
    ImGui::TextUnformatted(s.camera.c_str());
  }
  if (section("CPU reference")) {
    ImGui::Text("CPU reference at %dx%d", s.compareWidth, s.compareHeight);
    ImGui::SameLine();
    if (ImGui::Button("size / 2")) compareHeight = std::max(compareHeight / 2, kMinCompareHeight);
    ImGui::SameLine();
    if (ImGui::Button("size x 2")) compareHeight = std::min(compareHeight * 2, kMaxCompareHeight);
    button("compare this view with the CPU (V)", GLFW_KEY_V);
    if (s.differenceAvailable) {
      ImGui::SameLine();
      button(s.differenceShown ? "difference map (4): shown" : "difference map (4)", GLFW_KEY_4);
    }
    if (!s.compareState.empty()) ImGui::TextUnformatted(s.compareState.c_str());
    for (const std::string& line : s.compareLines) ImGui::TextUnformatted(line.c_str());
    if (s.differenceShown) {
      const auto swatch = [](const char* label, std::array<std::uint8_t, 3> c) {
        ImGui::ColorButton(label, ImVec4(c[0] / 255.f, c[1] / 255.f, c[2] / 255.f, 1.f),
                           ImGuiColorEditFlags_NoTooltip, ImVec2(10, 10));
        ImGui::SameLine();
        ImGui::TextUnformatted(label);
      };
      swatch("fate differs", kFateDiffersColour);
      ImGui::SameLine();
      swatch("object differs", kIdDiffersColour);
      ImGui::SameLine();
      swatch("neither escaped nor hit", kNoErrorColour);
      swatch("error 0 px", {0, 0, 0});
      ImGui::SameLine();
      swatch(fmt::format("{:g} px", kDifferenceScalePx).c_str(), {255, 255, 255});
      ImGui::SameLine();
      swatch("above", kAboveScaleColour);
    }
  }
  layout.width = ImGui::GetWindowWidth();
  layout.height = ImGui::GetWindowHeight();
  layout.scrollMaxY = ImGui::GetScrollMaxY();
  ImGui::End();
  return layout;
}

}  // namespace bendray
