// The kernel's descriptor set and push constants (the structs of gpu_scene.h; VulkanRenderer
// binds and fills them).

layout(local_size_x = BR_LOCAL_SIZE, local_size_y = BR_LOCAL_SIZE, local_size_z = 1) in;

layout(std430, set = 0, binding = BR_BINDING_PARAMS) readonly buffer ParamsBuffer { GpuParams params; };
layout(std430, set = 0, binding = BR_BINDING_MASSES) readonly buffer MassBuffer { GpuMass masses[]; };
layout(std430, set = 0, binding = BR_BINDING_PRIMITIVES) readonly buffer PrimitiveBuffer { GpuPrimitive primitives[]; };
layout(std430, set = 0, binding = BR_BINDING_MATERIALS) readonly buffer MaterialBuffer { GpuMaterial materials[]; };
layout(std430, set = 0, binding = BR_BINDING_LIGHTS) readonly buffer LightBuffer { GpuLight lights[]; };
// BVH nodes and triangles in BR_CHUNKS buffers each (gpu_scene.h); nodeAt / triangleAt pick one.
layout(std430, set = 0, binding = BR_BINDING_NODES) readonly buffer NodeBuffer0 { GpuBvhNode nodes0[]; };
layout(std430, set = 0, binding = BR_BINDING_NODES_1) readonly buffer NodeBuffer1 { GpuBvhNode nodes1[]; };
layout(std430, set = 0, binding = BR_BINDING_NODES_1 + 1) readonly buffer NodeBuffer2 { GpuBvhNode nodes2[]; };
layout(std430, set = 0, binding = BR_BINDING_NODES_1 + 2) readonly buffer NodeBuffer3 { GpuBvhNode nodes3[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES) readonly buffer TriangleBuffer0 { GpuTriangle triangles0[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES_1) readonly buffer TriangleBuffer1 { GpuTriangle triangles1[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES_1 + 1) readonly buffer TriangleBuffer2 { GpuTriangle triangles2[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES_1 + 2) readonly buffer TriangleBuffer3 { GpuTriangle triangles3[]; };
layout(std430, set = 0, binding = BR_BINDING_INSTANCES) readonly buffer InstanceBuffer { GpuInstance instances[]; };
layout(std430, set = 0, binding = BR_BINDING_SKY) readonly buffer SkyBuffer { vec4 sky[]; };
layout(set = 0, binding = BR_BINDING_SKY_IMAGE) uniform sampler2D skyImage;
// The pixel records in BR_CHUNKS buffers (gpu_scene.h); pixelAt / setPixel pick one.
layout(std430, set = 0, binding = BR_BINDING_PIXELS) buffer PixelBuffer0 { GpuPixel pixels0[]; };
layout(std430, set = 0, binding = BR_BINDING_PIXELS_1) buffer PixelBuffer1 { GpuPixel pixels1[]; };
layout(std430, set = 0, binding = BR_BINDING_PIXELS_1 + 1) buffer PixelBuffer2 { GpuPixel pixels2[]; };
layout(std430, set = 0, binding = BR_BINDING_PIXELS_1 + 2) buffer PixelBuffer3 { GpuPixel pixels3[]; };

layout(push_constant) uniform PushConstants { GpuPush tile; };
// Suspended rays (gpu_scene.h, BR_RAY_REALS; render/ray_state.glsl).
layout(std430, set = 0, binding = BR_BINDING_RAY_REALS) buffer RayRealBuffer { real rayReals[]; };
layout(std430, set = 0, binding = BR_BINDING_RAY_WORDS) buffer RayWordBuffer { uint rayWords[]; };
layout(std430, set = 0, binding = BR_BINDING_LIVE) buffer LiveBuffer {
  GpuLiveHeader liveHeader;
  uint live[];
};
