# A leader whose elbow_flex servo is mis-calibrated: its readings are 0.9 x the angle + 0.2 rad. The pipeline's
# elbow scale and offset that undo it are 1 / 0.9 = 1.1111 and -0.2 / 0.9 = -0.2222 (tune_test.sh recovers them).
stream: ../../recordings/so101_bipu_startled.csv
duration: 4
device-scale: [elbow_flex=0.9]
device-offset: [elbow_flex=0.2]
