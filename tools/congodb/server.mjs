// The MongoDB-wire-compatible server percas's MongoDB tests run against:
// CongoDB from @push.rocks/smartmongo 2.2.0 (see package.json for why the
// overrides). Usage: node server.mjs PORT [DATA_DIR]; with DATA_DIR the data
// survives a restart (the kill-and-restart test needs that).
import { congodb } from '@push.rocks/smartmongo';

const port = Number(process.argv[2] || 27117);
const dataDir = process.argv[3];
const options = { port, host: '127.0.0.1' };
if (dataDir) {
  options.storage = 'file';
  options.storagePath = dataDir;
}
const server = new congodb.CongoServer(options);
await server.start();
console.log(`congodb listening on 127.0.0.1:${port}${dataDir ? ' (data in ' + dataDir + ')' : ''}`);
const stop = async () => {
  await server.stop();
  process.exit(0);
};
process.on('SIGTERM', stop);
process.on('SIGINT', stop);
