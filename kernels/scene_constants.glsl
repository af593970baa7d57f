// The scene's switches as the kernel reads them: specialization constants where the host
// fixed them when it built the pipeline (VulkanRenderer, BR_SPEC_* in shared/gpu_scene.h),
// else (-1, a kernel built without them: the probe) the parameters. Fixed, each folds to
// a constant, so the compiler drops the branches of the other models, modes and
// backgrounds and unrolls the mass loops (docs/vulkan.md, "Specialization"). Include after
// the parameter buffer's declaration.

layout(constant_id = BR_SPEC_MODEL) const int kSpecModel = -1;
layout(constant_id = BR_SPEC_MODE) const int kSpecMode = -1;
layout(constant_id = BR_SPEC_ADAPTIVE) const int kSpecAdaptive = -1;
layout(constant_id = BR_SPEC_MASS_COUNT) const int kSpecMassCount = -1;
layout(constant_id = BR_SPEC_BACKGROUND) const int kSpecBackground = -1;

int sceneModel() { return kSpecModel >= 0 ? kSpecModel : params.model; }
int sceneMode() { return kSpecMode >= 0 ? kSpecMode : params.mode; }
int sceneMassCount() { return kSpecMassCount >= 0 ? kSpecMassCount : params.massCount; }
int sceneBackground() { return kSpecBackground >= 0 ? kSpecBackground : params.backgroundKind; }
// dopri5 inside regions (shared/gpu_scene.h, dopriInsideRegions).
bool sceneAdaptive() {
  return kSpecAdaptive >= 0 ? kSpecAdaptive == 1 : dopriInsideRegions(params.tolerance, params.mode);
}
