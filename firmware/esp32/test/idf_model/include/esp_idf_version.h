// Model of esp_idf_version.h. The test build picks the minor version so that
// both sides of the ESP-NOW send-callback guard are compiled.
#pragma once

#ifndef SG_MODEL_IDF_MINOR
#define SG_MODEL_IDF_MINOR 5
#endif

#define ESP_IDF_VERSION_MAJOR 5
#define ESP_IDF_VERSION_MINOR SG_MODEL_IDF_MINOR
#define ESP_IDF_VERSION_PATCH 3
#define ESP_IDF_VERSION_VAL(major, minor, patch) (((major) << 16) | ((minor) << 8) | (patch))
#define ESP_IDF_VERSION \
  ESP_IDF_VERSION_VAL(ESP_IDF_VERSION_MAJOR, ESP_IDF_VERSION_MINOR, ESP_IDF_VERSION_PATCH)
