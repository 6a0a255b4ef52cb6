"""The Wind tab: in 't Veld et al.'s wind-profile Kalman filter, its settings and consistency."""
