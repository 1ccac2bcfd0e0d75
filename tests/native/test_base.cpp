// test_base.cpp — the base layer's small helpers: the stats JSON writer and the union-find.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "base/json.h"
#include "base/union_find.h"

using namespace capscatter;

TEST(Json, FieldsInOrderNumbersAndNull) {
  JsonObject inner;
  inner.number("a", 0.1).number("b", std::numeric_limits<double>::quiet_NaN());
  const int32_t hist[3] = {1, 0, -2};
  JsonObject js;
  js.integer("n", 12345678901LL)
      .boolean("warm", false)
      .number("inf", INFINITY)
      .number("third", 1.0 / 3.0)
      .integers("h", hist, 3)
      .object("t", inner);
  EXPECT_EQ(js.str(),
            "{\"n\": 12345678901, \"warm\": false, \"inf\": null, \"third\": 0.3333333333, "
            "\"h\": [1, 0, -2], \"t\": {\"a\": 0.1, \"b\": null}}");
  EXPECT_EQ(JsonObject().str(), "{}");
  EXPECT_EQ(json_number(-2.5e-300), "-2.5e-300");
}

TEST(UnionFind, RootIsTheSmallestElementWhateverTheOrder) {
  UnionFind a(6), b(6);
  a.unite(5, 3);
  a.unite(3, 4);
  a.unite(4, 1);
  b.unite(1, 4);
  b.unite(4, 3);
  b.unite(3, 5);
  for (int32_t v : {1, 3, 4, 5}) {
    EXPECT_EQ(a.find(v), 1);
    EXPECT_EQ(b.find(v), 1);
  }
  EXPECT_EQ(a.find(0), 0);
  EXPECT_EQ(a.find(2), 2);
  a.unite(2, 0);
  EXPECT_EQ(a.find(2), 0);
  EXPECT_NE(a.find(2), a.find(5));
}
