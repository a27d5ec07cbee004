percas_annotator(point_counter
  ALGORITHM point_counter_algorithm point_counter.cc
  ADAPTER point_counter_annotator.cc
  LINKS percas)
