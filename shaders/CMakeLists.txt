# GLSL compute shaders and the renderer's vertex and fragment shaders, compiled to SPIR-V at build time and embedded (cmake/Shaders.cmake).
nvs_embed_shaders(TARGET nvs_shaders INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  SOURCES
    copy2d.comp eltwise.comp reduce_sum.comp empty.comp fma_peak.comp
    gemm_texel.comp gemm_tiled.comp conv_texel.comp conv_tiled.comp regrid.comp gather.comp channel_reduce.comp
    sum_rows.comp pointwise.comp batchnorm_stats.comp batchnorm_apply.comp maxpool.comp softmax.comp weighted_bce.comp
    iou.comp optimizer.comp random.comp col2im.comp conv_small.comp
    render_mesh.vert render_mesh.frag
  STORE64 gemm_texel.comp conv_texel.comp weighted_bce.comp conv_small.comp)
