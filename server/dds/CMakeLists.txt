# server/dds
