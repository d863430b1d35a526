stance_add_test(bvh_test bvh_test.cpp stance_export stance_figure)
