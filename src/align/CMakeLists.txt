mamm_add_stage(align SOURCES align.cpp align_options.cpp constraints.cpp metrics.cpp stream.cpp library_select.cpp DEPS mamm::patch mamm::ot)
