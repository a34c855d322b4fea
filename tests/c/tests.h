#ifndef MPM_TESTS_H
#define MPM_TESTS_H
#include <check.h>
void add_core_tests(Suite *s);
void add_api_tests(Suite *s);
void add_material_tests(Suite *s);
#endif
