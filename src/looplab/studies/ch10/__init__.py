"""``looplab reproduce ch10``: the book's chapter 10 (Pratumsuwan & Thongchaisuratkrul)."""
