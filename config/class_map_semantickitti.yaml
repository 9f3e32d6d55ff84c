# SemanticKITTI semantic ids -> the paper's classes (car, pedestrian, cyclist,
# background; "ignore" is left out of losses and metrics). The same table as
# roctomap::data::default_semantickitti_class_map(). Ids are the lower 16 bits
# of a .label entry; names follow semantic-kitti.yaml.
learning_map:
  0: ignore        # unlabeled
  1: ignore        # outlier
  10: car          # car
  11: background   # bicycle (parked, no rider)
  13: background   # bus
  15: background   # motorcycle
  16: background   # on-rails
  18: background   # truck
  20: background   # other-vehicle
  30: pedestrian   # person
  31: cyclist      # bicyclist
  32: background   # motorcyclist
  40: background   # road
  44: background   # parking
  48: background   # sidewalk
  49: background   # other-ground
  50: background   # building
  51: background   # fence
  52: background   # other-structure
  60: background   # lane-marking
  70: background   # vegetation
  71: background   # trunk
  72: background   # terrain
  80: background   # pole
  81: background   # traffic-sign
  99: background   # other-object
  252: car         # moving-car
  253: cyclist     # moving-bicyclist
  254: pedestrian  # moving-person
  255: background  # moving-motorcyclist
  256: background  # moving-on-rails
  257: background  # moving-bus
  258: background  # moving-truck
  259: background  # moving-other-vehicle
default: background
